//! Cross-crate validation tests (in `tests/tests/`), with a few shared helpers.

use coordinator::case::{resolve_str, Resolved};
use coordinator::io::in_process::run_coupled_to_dir;
use coordinator::io::structure::{open_links, StructureMode};
use fluid_bem::driver::{Observer, ObserverError};
use fluid_bem::dynamics::{Diagnostics, Simulation};
use fluid_bem::io::run::RunReport;
use std::path::PathBuf;

/// Path of a file under the repository's `cases/` directory.
pub fn case_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("cases")
        .join(name)
}

/// Text of a case file.
pub fn case_text(name: &str) -> String {
    std::fs::read_to_string(case_path(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Period from the zero crossings of `w` about its mean over whole periods (linear
/// interpolation between steps); also the number of half periods used.
pub fn period_from_crossings(t: &[f64], w: &[f64]) -> (f64, usize) {
    let (lo, hi) = w
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
    let mean = 0.5 * (lo + hi);
    let mut crossings = Vec::new();
    for i in 1..w.len() {
        let (x0, x1) = (w[i - 1] - mean, w[i] - mean);
        if (x0 < 0.0) != (x1 < 0.0) {
            crossings.push(t[i - 1] - x0 * (t[i] - t[i - 1]) / (x1 - x0));
        }
    }
    // an even number of half periods, so that an error in the mean cancels
    let mut halves = crossings.len().saturating_sub(1);
    halves -= halves % 2;
    assert!(halves >= 4, "too few crossings: {crossings:?}");
    (
        2.0 * (crossings[halves] - crossings[0]) / halves as f64,
        halves,
    )
}

/// Least-squares fit of m + A cos(omega t) + B sin(omega t): the residual for one omega.
fn fit_residual(t: &[f64], w: &[f64], omega: f64) -> f64 {
    let rows: Vec<[f64; 3]> = t
        .iter()
        .map(|&t| [1.0, (omega * t).cos(), (omega * t).sin()])
        .collect();
    let mut m = [[0.0; 3]; 3];
    let mut rhs = [0.0; 3];
    for (row, &y) in rows.iter().zip(w) {
        for i in 0..3 {
            rhs[i] += row[i] * y;
            for j in 0..3 {
                m[i][j] += row[i] * row[j];
            }
        }
    }
    // Cramer's rule (3 x 3, well conditioned over several periods)
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    let x: [f64; 3] = std::array::from_fn(|c| {
        let mut mc = m;
        for (row, v) in mc.iter_mut().zip(rhs) {
            row[c] = v;
        }
        det(&mc) / d
    });
    rows.iter()
        .zip(w)
        .map(|(row, &y)| (row[0] * x[0] + row[1] * x[1] + row[2] * x[2] - y).powi(2))
        .sum()
}

/// The omega of the best fit near `guess` (golden section over +-5 %).
pub fn fitted_omega(t: &[f64], w: &[f64], guess: f64) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (0.95 * guess, 1.05 * guess);
    for _ in 0..80 {
        let x1 = hi - g * (hi - lo);
        let x2 = lo + g * (hi - lo);
        if fit_residual(t, w, x1) < fit_residual(t, w, x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    0.5 * (lo + hi)
}

/// Runs a resolved case as `bubblefsi run --structure in-process` does (every structure in
/// this process, behind the protocol's in-process transport), into a temporary directory
/// named by `tag` that is removed afterwards; `observer` sees every step. The directory is
/// this call's own (a counter in its name), so tests running in parallel may share a tag.
pub fn run_in_process(resolved: Resolved, tag: &str, observer: &mut dyn Observer) -> RunReport {
    static RUNS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("bubblefsi-{tag}-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let links = open_links(
        &resolved.structures,
        resolved.scales,
        &StructureMode::InProcess,
        &dir,
        resolved.supervision(),
    )
    .unwrap_or_else(|e| panic!("{tag}: {e}"));
    let report = run_coupled_to_dir(resolved, &dir, observer, links)
        .unwrap_or_else(|e| panic!("{tag}: {e}"));
    let _ = std::fs::remove_dir_all(&dir);
    report
}

/// One run of a shipped case, shared by the tests of this binary that read it.
pub struct SharedRun {
    /// The run's outcome and summary.
    pub report: RunReport,
    /// The axial track of body 0's node 0 (the sphere's top in the sphere scenes).
    pub top: NodeTracks,
}

/// `cases/{case}.toml` run once per test binary by [`run_in_process`], its body 0's node 0
/// tracked, and handed to every test that asks for it (the sphere-1.5 scenes are read both by
/// the energy test and by the Figure 5 trends). A test that asks while the run is under way
/// waits for it instead of running it again.
pub fn shared_case_run(case: &str) -> &'static SharedRun {
    use std::collections::BTreeMap;
    use std::sync::{Mutex, OnceLock};
    type Cell = &'static OnceLock<SharedRun>;
    static RUNS: Mutex<BTreeMap<String, Cell>> = Mutex::new(BTreeMap::new());
    let cell: Cell = *RUNS
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
        .entry(case.to_string())
        .or_insert_with(|| Box::leak(Box::new(OnceLock::new())));
    cell.get_or_init(|| {
        let resolved = resolve_str(&case_text(&format!("{case}.toml")))
            .unwrap_or_else(|e| panic!("{case}: {e}"));
        let mut top = NodeTracks::new(vec![(0, 0)]);
        let report = run_in_process(resolved, case, &mut top);
        SharedRun { report, top }
    })
}

/// A step observer that records, at every accepted step, the time, the bubble's volume and the
/// axial displacement of chosen body nodes from their first recorded position (all
/// nondimensional: T, R_max^3, R_max).
pub struct NodeTracks {
    /// (body, node) per track.
    nodes: Vec<(usize, usize)>,
    reference: Vec<f64>,
    pub t: Vec<f64>,
    pub volume: Vec<f64>,
    /// Per track, its axial displacement at every step.
    pub uz: Vec<Vec<f64>>,
}

impl NodeTracks {
    /// Tracks of the nodes `(body, node)`.
    pub fn new(nodes: Vec<(usize, usize)>) -> Self {
        NodeTracks {
            uz: vec![Vec::new(); nodes.len()],
            nodes,
            reference: Vec::new(),
            t: Vec::new(),
            volume: Vec::new(),
        }
    }
}

impl Observer for NodeTracks {
    fn on_step(&mut self, sim: &Simulation, d: &Diagnostics) -> Result<(), ObserverError> {
        let bodies = &sim.snapshot().bodies;
        if self.reference.is_empty() {
            self.reference = self
                .nodes
                .iter()
                .map(|&(b, j)| bodies[b].point(j)[1])
                .collect();
        }
        self.t.push(d.t);
        self.volume.push(d.volume);
        for (k, &(b, j)) in self.nodes.iter().enumerate() {
            self.uz[k].push(bodies[b].point(j)[1] - self.reference[k]);
        }
        Ok(())
    }
}

/// The liquid's added-mass operator on the wetted nodes of structure `index` of the case
/// `text`, at its initial state, in SI (`coordinator::io::modes`, the operator the coupled runs
/// hand the structure with `[coupling] added_mass = true`).
pub fn wetted_added_mass_operator(text: &str, index: usize) -> Vec<f64> {
    let resolved = resolve_str(text).unwrap();
    let spec = resolved.structures[index].clone();
    let scales = resolved.scales;
    let sim = Simulation::new(resolved.scene).unwrap();
    coordinator::io::modes::wetted_added_mass_operator(&sim, &spec, scales).unwrap()
}
