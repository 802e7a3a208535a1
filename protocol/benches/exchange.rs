//! Round trip of one step exchange (N pressures out; N x 2 displacements and N x 2
//! velocities back, axisymmetric) for N = 100, 10^4, 10^6: the iceoryx2 transport to a
//! structure in another process against the in-process transport. Figures in
//! `BENCHMARKS.md` (section "Coupling protocol").

use std::process::{Command, Stdio};
use std::time::Duration;

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use protocol::testing::{axisymmetric_arc, bit_pattern_loads, unique_ipc_config, EchoSolver};
use protocol::{
    Client, ClientExpectations, ClientTransport, IpcClientTransport, LoadKind, LocalTransport,
    StepFlags, StepReply, StepRequest,
};

const SIZES: [usize; 3] = [100, 10_000, 1_000_000];

fn bench_client<T: ClientTransport>(
    c: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    n: usize,
    client: &mut Client<T>,
) {
    let p = bit_pattern_loads(n, 1);
    let mut step = 0u64;
    let mut reply = StepReply::default();
    c.bench_with_input(BenchmarkId::new(format!("{name}/copy"), n), &n, |b, _| {
        b.iter(|| {
            step += 1;
            let req = StepRequest {
                step,
                time: 0.0,
                dt: 1.0,
                iteration: 0,
                flags: StepFlags::NONE,
                load_kind: LoadKind::Pressure,
                loads: &p,
            };
            client.step_into(&req, &mut reply).unwrap();
            black_box(reply.displacements[0]);
        })
    });
    c.bench_with_input(BenchmarkId::new(format!("{name}/view"), n), &n, |b, _| {
        b.iter(|| {
            step += 1;
            let req = StepRequest {
                step,
                time: 0.0,
                dt: 1.0,
                iteration: 0,
                flags: StepFlags::NONE,
                load_kind: LoadKind::Pressure,
                loads: &p,
            };
            black_box(
                client
                    .step_with(&req, |v| v.velocities[v.velocities.len() - 1])
                    .unwrap(),
            );
        })
    });
}

fn exchange(c: &mut Criterion) {
    let mut g = c.benchmark_group("exchange");
    g.warm_up_time(Duration::from_millis(500));
    for n in SIZES {
        g.throughput(Throughput::Elements(n as u64));
        let (time, samples) = if n >= 1_000_000 { (4, 20) } else { (3, 50) };
        g.measurement_time(Duration::from_secs(time));
        g.sample_size(samples);

        let mut local = Client::connect(
            LocalTransport::new(EchoSolver::new(axisymmetric_arc(n))).unwrap(),
            &ClientExpectations::default(),
        )
        .unwrap();
        bench_client(&mut g, "in-process", n, &mut local);
        local.shutdown().unwrap();

        // blocking at once (the default), then a 50 us and a 200 us adaptive spin on both sides
        for (name, spin_us) in [
            ("iceoryx2", 0u64),
            ("iceoryx2-spin50", 50),
            ("iceoryx2-spin200", 200),
        ] {
            let mut cfg = unique_ipc_config("bench");
            cfg.initial_max_values = 4 * n;
            cfg.spin = Duration::from_micros(spin_us);
            let mut child = Command::new(env!("CARGO_BIN_EXE_protocol-test-structure"))
                .args(["--prefix", &cfg.prefix, "--service", &cfg.service_base])
                .args(["--nodes", &n.to_string()])
                .args(["--spin-us", &spin_us.to_string()])
                .stdin(Stdio::null())
                .spawn()
                .unwrap();
            let t = IpcClientTransport::connect(&cfg).unwrap();
            let mut ipc = Client::connect(t, &ClientExpectations::default()).unwrap();
            bench_client(&mut g, name, n, &mut ipc);
            ipc.shutdown().unwrap();
            child.wait().unwrap();
        }
    }
    g.finish();
}

criterion_group!(benches, exchange);
criterion_main!(benches);
