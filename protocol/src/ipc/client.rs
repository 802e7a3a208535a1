//! The fluid's side of the iceoryx2 transport: the client of the handshake and step services.

use super::*;

struct ClientPorts {
    // Field order is drop order: ports, then services, then the node.
    step: StepClient,
    handshake: HandshakeClient,
    notifier: Notifier<ipc::Service>,
    listener: Listener<ipc::Service>,
    step_service: StepService,
    handshake_service: HandshakeService,
    wake_structure: event::PortFactory<ipc::Service>,
    _wake_fluid: event::PortFactory<ipc::Service>,
    node: Node<ipc::Service>,
}

/// The fluid's iceoryx2 transport (not `Send`: create it in the thread that uses it).
pub struct IpcClientTransport {
    base: Base,
    ports: Option<ClientPorts>,
    /// The step and iteration a structure did not answer within the step timeout: the
    /// session is stuck there, so every later exchange (the shutdown too) fails at once with
    /// the same error instead of waiting another step timeout.
    hung: Cell<Option<(u64, u32)>>,
    /// A wait was cut by the interrupt without an answer: the structure is not answering, so
    /// the shutdown is not waited for either.
    cut: Cell<bool>,
}

impl IpcClientTransport {
    /// Creates this process's node in the run's domain, opens (or creates) the run's services
    /// and waits until the structure's server and listener exist (up to `connect_timeout`).
    pub fn connect(cfg: &IpcConfig) -> Result<Self, ProtocolError> {
        cfg.check()?;
        let iox = cfg.iceoryx_config()?;
        let names = cfg.service_names();
        let node = create_node(cfg, &iox, "bubblefsi-fluid")?;
        let step_service = open_step_service(&node, &names.step)?;
        let handshake_service = open_handshake_service(&node, &names.handshake)?;
        let wake_structure = open_event_service(&node, &names.wake_structure)?;
        let wake_fluid = open_event_service(&node, &names.wake_fluid)?;
        let step = step_service
            .client_builder()
            .initial_max_slice_len(cfg.initial_max_values.max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| ProtocolError::ipc(format!("create a client of '{}'", names.step), e))?;
        let handshake = handshake_service
            .client_builder()
            .initial_max_slice_len(64)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| {
                ProtocolError::ipc(format!("create a client of '{}'", names.handshake), e)
            })?;
        let listener = wake_fluid.listener_builder().create().map_err(|e| {
            ProtocolError::ipc(format!("create a listener of '{}'", names.wake_fluid), e)
        })?;
        let notifier = wake_structure
            .notifier_builder()
            .default_event_id(EventId::new(wire::EVENT_REQUEST_SENT))
            .create()
            .map_err(|e| {
                ProtocolError::ipc(
                    format!("create a notifier of '{}'", names.wake_structure),
                    e,
                )
            })?;
        let mut me = Self {
            base: Base {
                cfg: cfg.clone(),
                iox,
                peer: None,
                role_of_peer: "structure",
                spin_state: Cell::default(),
                interrupted_at: Cell::new(None),
            },
            ports: Some(ClientPorts {
                step,
                handshake,
                notifier,
                listener,
                step_service,
                handshake_service,
                wake_structure,
                _wake_fluid: wake_fluid,
                node,
            }),
            hung: Cell::new(None),
            cut: Cell::new(false),
        };
        {
            let p = me.ports.as_ref().expect("just set");
            Base::wait_for(
                cfg.connect_timeout,
                cfg.interrupt,
                &format!(
                    "no structure server appeared on '{}' in domain '{}'",
                    names.step, cfg.prefix
                ),
                &mut || {
                    p.step_service.dynamic_config().number_of_servers() >= 1
                        && p.handshake_service.dynamic_config().number_of_servers() >= 1
                        && p.wake_structure.dynamic_config().number_of_listeners() >= 1
                },
            )?;
            let mut id = None;
            p.step_service.dynamic_config().list_servers(|d| {
                id = Some(d.node_id);
                CallbackProgression::Stop
            });
            let id = id.ok_or_else(|| {
                ProtocolError::Malformed("the structure server vanished while connecting".into())
            })?;
            let description = describe("structure", id, &me.base.iox);
            me.base.peer = Some(Peer { id, description });
        }
        Ok(me)
    }

    fn ports(&self) -> Result<&ClientPorts, ProtocolError> {
        self.ports.as_ref().ok_or(ProtocolError::ShutDown)
    }
}

impl ClientTransport for IpcClientTransport {
    fn handshake(
        &mut self,
        hello: &HandshakeHeader,
    ) -> Result<(HandshakeHeader, Vec<u8>), ProtocolError> {
        let p = self.ports()?;
        let req = p
            .handshake
            .loan_slice_uninit(0)
            .map_err(|e| ProtocolError::ipc("loan the hello", e))?;
        let mut req = req.write_from_slice(&[]);
        *req.user_header_mut() = *hello;
        let pending = req
            .send()
            .map_err(|e| ProtocolError::ipc("send the hello", e))?;
        p.notifier
            .notify()
            .map_err(|e| ProtocolError::ipc("notify the structure", e))?;
        let during = " while waiting for the handshake";
        let deadline = Instant::now() + self.base.cfg.connect_timeout;
        let servers = || p.handshake_service.dynamic_config().number_of_servers();
        let got = self.base.wait(
            &p.node,
            &p.listener,
            Some(deadline),
            None,
            during,
            &servers,
            &mut || match pending.receive() {
                Ok(Some(r)) => Ok(Some((*r.user_header(), r.payload().to_vec()))),
                Ok(None) => Ok(None),
                Err(e) => Err(ProtocolError::ipc("receive the handshake", e)),
            },
        )?;
        match got {
            Waited::Got(r) => Ok(r),
            Waited::TimedOut => Err(ProtocolError::ConnectTimeout {
                what: format!("{} did not answer the hello", self.base.peer_name()),
                timeout: self.base.cfg.connect_timeout,
            }),
            Waited::Interrupted => {
                self.cut.set(true);
                Err(ProtocolError::Interrupted {
                    during: format!("{during} of {}", self.base.peer_name()),
                })
            }
        }
    }

    fn exchange(
        &mut self,
        header: &StepRequestHeader,
        loads: &[f64],
        on_reply: &mut ReplyHandler<'_>,
    ) -> Result<(), ProtocolError> {
        if let Some((step, iteration)) = self.hung.get() {
            return Err(ProtocolError::StepTimeout {
                peer: self.base.peer_name(),
                step,
                iteration,
                timeout: self.base.cfg.step_timeout,
            });
        }
        let shutdown = StepFlags(header.flags).contains(StepFlags::SHUTDOWN);
        let during = format!(
            " while waiting for the reply to step {} iteration {}",
            header.step, header.iteration
        );
        let interrupted = || ProtocolError::Interrupted {
            during: format!("{during} of {}", self.base.peer_name()),
        };
        // Interrupted: no new request after the grace, no shutdown to a structure that has
        // stopped answering.
        let not_before = shutdown.then(Instant::now);
        let cut_passed = self
            .base
            .interrupt_cut(not_before)
            .is_some_and(|c| Instant::now() >= c);
        if (shutdown && self.cut.get()) || (!shutdown && cut_passed) {
            return Err(interrupted());
        }
        let p = self.ports()?;
        let req = p.step.loan_slice_uninit(loads.len()).map_err(|e| {
            ProtocolError::ipc(format!("loan a request of {} values", loads.len()), e)
        })?;
        let mut req = req.write_from_slice(loads);
        *req.user_header_mut() = *header;
        let pending = req
            .send()
            .map_err(|e| ProtocolError::ipc("send the step request", e))?;
        p.notifier
            .notify()
            .map_err(|e| ProtocolError::ipc("notify the structure", e))?;
        let deadline = Instant::now() + self.base.cfg.step_timeout;
        let servers = || p.step_service.dynamic_config().number_of_servers();
        let got = self.base.wait(
            &p.node,
            &p.listener,
            Some(deadline),
            not_before,
            &during,
            &servers,
            &mut || {
                pending
                    .receive()
                    .map_err(|e| ProtocolError::ipc("receive the step reply", e))
            },
        )?;
        match got {
            Waited::Got(r) => on_reply(r.user_header(), r.payload()),
            Waited::TimedOut => {
                self.hung.set(Some((header.step, header.iteration)));
                Err(ProtocolError::StepTimeout {
                    peer: self.base.peer_name(),
                    step: header.step,
                    iteration: header.iteration,
                    timeout: self.base.cfg.step_timeout,
                })
            }
            Waited::Interrupted => {
                self.cut.set(true);
                Err(interrupted())
            }
        }
    }

    fn peer(&self) -> String {
        self.base.peer_name()
    }
}

impl Drop for IpcClientTransport {
    fn drop(&mut self) {
        if self.ports.take().is_some() {
            // A hung structure will not leave by itself: no grace (its driver kills it and
            // cleans the domain up, see `clean_domain`).
            let grace = if self.hung.get().is_some() || self.cut.get() {
                Duration::ZERO
            } else {
                Duration::from_millis(500)
            };
            self.base.remove_domain(grace);
        }
    }
}
