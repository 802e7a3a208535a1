//! The structure's side of the iceoryx2 transport: the server of the handshake and step services.

use super::*;

struct ServerPorts {
    step: StepServer,
    handshake: HandshakeServer,
    notifier: Notifier<ipc::Service>,
    listener: Listener<ipc::Service>,
    step_service: StepService,
    _handshake_service: HandshakeService,
    _wake_structure: event::PortFactory<ipc::Service>,
    wake_fluid: event::PortFactory<ipc::Service>,
    node: Node<ipc::Service>,
}

/// The structure's iceoryx2 transport (not `Send`: create it in the thread that uses it).
pub struct IpcServerTransport {
    base: Base,
    ports: Option<ServerPorts>,
}

impl IpcServerTransport {
    /// Creates this process's node in the run's domain, the run's services, the servers and
    /// the wake-up ports; the fluid may connect from then on.
    pub fn create(cfg: &IpcConfig) -> Result<Self, ProtocolError> {
        cfg.check()?;
        let iox = cfg.iceoryx_config()?;
        let names = cfg.service_names();
        let node = create_node(cfg, &iox, "bubblefsi-structure")?;
        let step_service = open_step_service(&node, &names.step)?;
        let handshake_service = open_handshake_service(&node, &names.handshake)?;
        let wake_structure = open_event_service(&node, &names.wake_structure)?;
        let wake_fluid = open_event_service(&node, &names.wake_fluid)?;
        let step = step_service
            .server_builder()
            .initial_max_slice_len(cfg.initial_max_values.max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_responses_per_request(2)
            .create()
            .map_err(|e| ProtocolError::ipc(format!("create the server of '{}'", names.step), e))?;
        let handshake = handshake_service
            .server_builder()
            .initial_max_slice_len(4096)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_responses_per_request(2)
            .create()
            .map_err(|e| {
                ProtocolError::ipc(format!("create the server of '{}'", names.handshake), e)
            })?;
        let notifier = wake_fluid
            .notifier_builder()
            .default_event_id(EventId::new(wire::EVENT_RESPONSE_SENT))
            .create()
            .map_err(|e| {
                ProtocolError::ipc(format!("create a notifier of '{}'", names.wake_fluid), e)
            })?;
        let listener = wake_structure.listener_builder().create().map_err(|e| {
            ProtocolError::ipc(
                format!("create a listener of '{}'", names.wake_structure),
                e,
            )
        })?;
        Ok(Self {
            base: Base {
                cfg: cfg.clone(),
                iox,
                peer: None,
                role_of_peer: "fluid",
                spin_state: Cell::default(),
                interrupted_at: Cell::new(None),
            },
            ports: Some(ServerPorts {
                step,
                handshake,
                notifier,
                listener,
                step_service,
                _handshake_service: handshake_service,
                _wake_structure: wake_structure,
                wake_fluid,
                node,
            }),
        })
    }

    fn ports(&self) -> Result<&ServerPorts, ProtocolError> {
        self.ports.as_ref().ok_or(ProtocolError::ShutDown)
    }
}

struct IpcResponder<'a> {
    active: &'a iceoryx2::active_request::ActiveRequest<
        ipc::Service,
        [f64],
        StepRequestHeader,
        [f64],
        StepReplyHeader,
    >,
    notifier: &'a Notifier<ipc::Service>,
}

impl Responder for IpcResponder<'_> {
    fn reply(
        &mut self,
        header: &StepReplyHeader,
        len: usize,
        fill: &mut dyn FnMut(&mut [f64]) -> bool,
    ) -> Result<bool, ProtocolError> {
        let mut resp = self
            .active
            .loan_slice_uninit(len)
            .map_err(|e| ProtocolError::ipc(format!("loan a reply of {len} values"), e))?;
        *resp.user_header_mut() = *header;
        let buf = resp.payload_mut();
        // SAFETY: the chunk is shared memory mapped from the OS, so its bytes are initialised
        // (zero or an earlier message), and every bit pattern is a valid f64.
        let buf: &mut [f64] =
            unsafe { &mut *(buf as *mut [std::mem::MaybeUninit<f64>] as *mut [f64]) };
        if !fill(buf) {
            return Ok(false);
        }
        // SAFETY: as above, and `fill` wrote the values.
        let resp = unsafe { resp.assume_init() };
        resp.send()
            .map_err(|e| ProtocolError::ipc("send the reply", e))?;
        self.notifier
            .notify()
            .map_err(|e| ProtocolError::ipc("notify the fluid", e))?;
        Ok(true)
    }
}

impl ServerTransport for IpcServerTransport {
    fn handshake(
        &mut self,
        respond: &mut dyn FnMut(&HandshakeHeader) -> (HandshakeHeader, Vec<u8>),
    ) -> Result<(), ProtocolError> {
        let names = self.base.cfg.service_names();
        let timeout = self.base.cfg.connect_timeout;
        let deadline = Instant::now() + timeout;
        let active = {
            let p = self.ports()?;
            let no_peer_yet = || 1usize;
            let got = self.base.wait(
                &p.node,
                &p.listener,
                Some(deadline),
                None,
                " while waiting for the hello",
                &no_peer_yet,
                &mut || {
                    p.handshake
                        .receive()
                        .map_err(|e| ProtocolError::ipc("receive the hello", e))
                },
            )?;
            match got {
                Waited::Got(a) => a,
                Waited::TimedOut => {
                    return Err(ProtocolError::ConnectTimeout {
                        what: format!(
                            "no fluid client sent a hello on '{}' in domain '{}'",
                            names.handshake, self.base.cfg.prefix
                        ),
                        timeout,
                    })
                }
                Waited::Interrupted => {
                    return Err(ProtocolError::Interrupted {
                        during: " while waiting for the hello".into(),
                    })
                }
            }
        };
        // Identify the fluid by its client on the step service (created before the hello).
        let p = self.ports.as_ref().ok_or(ProtocolError::ShutDown)?;
        Base::wait_for(
            timeout,
            None,
            &format!("the fluid opened no client on '{}'", names.step),
            &mut || p.step_service.dynamic_config().number_of_clients() >= 1,
        )?;
        let mut id = None;
        p.step_service.dynamic_config().list_clients(|d| {
            id = Some(d.node_id);
            CallbackProgression::Stop
        });
        if let Some(id) = id {
            let description = describe("fluid", id, &self.base.iox);
            self.base.peer = Some(Peer { id, description });
        }
        // The first wake-up must find the fluid's listener.
        Base::wait_for(
            timeout,
            None,
            &format!("the fluid opened no listener on '{}'", names.wake_fluid),
            &mut || p.wake_fluid.dynamic_config().number_of_listeners() >= 1,
        )?;
        let (header, bytes) = respond(active.user_header());
        let resp = active.loan_slice_uninit(bytes.len()).map_err(|e| {
            ProtocolError::ipc(format!("loan a handshake of {} bytes", bytes.len()), e)
        })?;
        let mut resp = resp.write_from_slice(&bytes);
        *resp.user_header_mut() = header;
        resp.send()
            .map_err(|e| ProtocolError::ipc("send the handshake", e))?;
        p.notifier
            .notify()
            .map_err(|e| ProtocolError::ipc("notify the fluid", e))?;
        Ok(())
    }

    fn serve_step(&mut self, handle: &mut RequestHandler<'_>) -> Result<(), ProtocolError> {
        let p = self.ports()?;
        let deadline = self.base.cfg.idle_timeout.map(|t| Instant::now() + t);
        let clients = || p.step_service.dynamic_config().number_of_clients();
        let got = self.base.wait(
            &p.node,
            &p.listener,
            deadline,
            None,
            " while waiting for the next request",
            &clients,
            &mut || {
                p.step
                    .receive()
                    .map_err(|e| ProtocolError::ipc("receive a step request", e))
            },
        )?;
        let active = match got {
            Waited::Got(a) => a,
            Waited::TimedOut => {
                return Err(ProtocolError::IdleTimeout {
                    peer: self.base.peer_name(),
                    timeout: self.base.cfg.idle_timeout.unwrap_or_default(),
                })
            }
            Waited::Interrupted => {
                return Err(ProtocolError::Interrupted {
                    during: " while waiting for the next request".into(),
                })
            }
        };
        let mut responder = IpcResponder {
            active: &active,
            notifier: &p.notifier,
        };
        handle(active.user_header(), active.payload(), &mut responder)
    }

    fn linger(&mut self, max: Duration) -> Result<(), ProtocolError> {
        let p = self.ports()?;
        let clients = || p.step_service.dynamic_config().number_of_clients();
        let got = self.base.wait(
            &p.node,
            &p.listener,
            Some(Instant::now() + max),
            None,
            " while lingering after a refusal",
            &clients,
            &mut || {
                p.step
                    .receive()
                    .map_err(|e| ProtocolError::ipc("receive a step request", e))
            },
        );
        if let Ok(Waited::Got(active)) = got {
            let h = active.user_header();
            let ack = StepReplyHeader {
                magic: wire::MAGIC,
                status: wire::STATUS_SHUTDOWN_ACK,
                step: h.step,
                iteration: h.iteration,
                protocol_version: crate::PROTOCOL_VERSION,
                ..Default::default()
            };
            let mut responder = IpcResponder {
                active: &active,
                notifier: &p.notifier,
            };
            responder.reply(&ack, 0, &mut |_| true)?;
        }
        // Peer gone, dead or silent: nothing more to wait for.
        Ok(())
    }

    fn peer(&self) -> String {
        self.base.peer_name()
    }
}

impl Drop for IpcServerTransport {
    fn drop(&mut self) {
        if self.ports.take().is_some() {
            self.base.remove_domain(Duration::from_millis(100));
        }
    }
}
