//! `weirsph bench`: speed of named cases, measured in one process so that
//! ratios (1 vs 2 threads, resolution against resolution) are comparable on
//! a shared machine.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;
use weirsph::error::Result;
use weirsph::scene::Scene;
use weirsph::simulation::Simulation;

/// Options of a benchmark run.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Output folder (bench.json).
    pub out: PathBuf,
    /// Steps timed per case and thread count.
    pub steps: u64,
    /// Cases as `scene@H/dx`.
    pub cases: Vec<(String, f64)>,
    /// Thread counts to time.
    pub threads: Vec<usize>,
    /// Simulated time (s) run untimed before the timed steps: the flow of
    /// a case changes over its run (case D: the nappe lands on the bed
    /// from about 0.35 s, water leaves through the outflow from about
    /// 0.6 s), and with it the cost of a step.
    pub from: f64,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            out: PathBuf::from("out/bench"),
            steps: 200,
            cases: vec![
                ("tank".into(), 60.0),
                ("weir-paper".into(), 20.0),
                ("weir-paper".into(), 40.0),
                ("weir-paper".into(), 80.0),
            ],
            threads: vec![1, 2],
            from: 0.0,
        }
    }
}

/// One timed case at one thread count.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchRow {
    /// Scene.
    pub scene: String,
    /// H/Δx.
    pub h_over_dx: f64,
    /// Simulated time (s) the timed steps start from.
    pub from_s: f64,
    /// Threads.
    pub threads: usize,
    /// Particles (all kinds) at the start.
    pub particles: usize,
    /// Fluid particles at the start.
    pub fluid_particles: usize,
    /// Steps timed.
    pub steps: u64,
    /// Mean time step (s).
    pub dt: f64,
    /// Wall time of the timed steps (s), neighbour search included.
    pub wall_s: f64,
    /// Particle-steps per second.
    pub particle_steps_per_s: f64,
    /// Ordered pairs within the support, over every force evaluation, per second.
    pub pair_interactions_per_s: f64,
    /// Wall seconds per simulated second.
    pub wall_per_simulated_s: f64,
    /// Projected wall time of the scene's full run (s) at this step cost.
    pub projected_full_run_s: f64,
    /// Wall time per particle-step (ns).
    pub ns_per_particle_step: f64,
    /// Speed-up over the 1-thread row of the same case (if timed).
    pub speedup: Option<f64>,
    /// Whether the state after the timed steps is bit-identical to the 1-thread run.
    pub identical_to_1_thread: Option<bool>,
    /// Peak resident memory of the process so far, per particle (bytes).
    pub peak_rss_bytes_per_particle: Option<f64>,
    /// Timed steps that built new neighbour lists (the others kept an
    /// earlier step's).
    pub list_builds: u64,
}

fn peak_rss_bytes() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Runs the benchmark, prints a table and writes `bench.json`.
pub fn run(opts: &BenchOptions) -> Result<Vec<BenchRow>> {
    std::fs::create_dir_all(&opts.out)?;
    let mut rows: Vec<BenchRow> = Vec::new();
    for (name, n) in &opts.cases {
        let mut scene = Scene::builtin(name)?;
        scene.set_h_over_dx(*n)?;
        let t_end = scene.t_end();
        let mut reference: Option<(f64, weirsph::sph::particles::Particles)> = None;
        // The state the timed steps start from, run up to once (on the
        // most threads; the bits do not depend on it).
        let start_state = if opts.from > 0.0 {
            let mut sim = Simulation::new(scene.clone())?;
            sim.set_threads(opts.threads.iter().copied().max().unwrap_or(1))?;
            eprintln!("bench {name} H/dx={n}: running up to t = {} s", opts.from);
            sim.advance_to(opts.from)?;
            Some(sim.save_state())
        } else {
            None
        };
        for &th in &opts.threads {
            let mut sim = match &start_state {
                Some(bytes) => Simulation::from_state(bytes)?,
                None => Simulation::new(scene.clone())?,
            };
            sim.set_threads(th)?;
            let t0 = sim.time();
            let particles = sim.particles().len();
            let fluid = sim.particles().count(weirsph::sph::particles::Kind::Fluid);
            eprintln!(
                "bench {name} H/dx={n}, {th} thread(s): {particles} particles, {} steps",
                opts.steps
            );
            let pairs0 = sim.total_pairs();
            let reuses0 = sim.list_reuses();
            let start = Instant::now();
            let mut psteps = 0u64;
            for _ in 0..opts.steps {
                psteps += sim.particles().len() as u64;
                sim.step_until(f64::MAX)?;
            }
            let wall = start.elapsed().as_secs_f64();
            let simulated = sim.time() - t0;
            let dt = simulated / opts.steps as f64;
            let pairs = (sim.total_pairs() - pairs0) as f64;
            let (speedup, identical) = match (&reference, th) {
                (None, 1) => {
                    reference = Some((wall, sim.particles().clone()));
                    (Some(1.0), Some(true))
                }
                (Some((w1, p1)), _) => (Some(w1 / wall), Some(p1 == sim.particles())),
                _ => (None, None),
            };
            rows.push(BenchRow {
                scene: name.clone(),
                h_over_dx: *n,
                from_s: t0,
                threads: th,
                particles,
                fluid_particles: fluid,
                steps: opts.steps,
                dt,
                wall_s: wall,
                particle_steps_per_s: psteps as f64 / wall,
                pair_interactions_per_s: pairs / wall,
                wall_per_simulated_s: wall / simulated,
                projected_full_run_s: wall / simulated * t_end,
                ns_per_particle_step: wall / psteps as f64 * 1e9,
                speedup,
                identical_to_1_thread: identical,
                peak_rss_bytes_per_particle: peak_rss_bytes().map(|b| b / particles as f64),
                list_builds: opts.steps - (sim.list_reuses() - reuses0),
            });
        }
    }
    let mut t = String::new();
    let _ = writeln!(t, "| case | threads | particles | steps | dt (s) | wall (s) | particle-steps/s | pairs/s | wall s / sim s | full run (s, projected) | ns / particle-step | speed-up | identical | list builds |");
    let _ = writeln!(
        t,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in &rows {
        let _ = writeln!(
            t,
            "| {} H/dx={}{} | {} | {} | {} | {:.2e} | {:.2} | {:.2} M | {:.1} M | {:.1} | {:.0} | {:.0} | {} | {} | {} |",
            r.scene,
            r.h_over_dx,
            if r.from_s > 0.0 {
                format!(" from t = {} s", r.from_s)
            } else {
                String::new()
            },
            r.threads,
            r.particles,
            r.steps,
            r.dt,
            r.wall_s,
            r.particle_steps_per_s / 1e6,
            r.pair_interactions_per_s / 1e6,
            r.wall_per_simulated_s,
            r.projected_full_run_s,
            r.ns_per_particle_step,
            r.speedup.map(|s| format!("{s:.2}")).unwrap_or("-".into()),
            r.identical_to_1_thread.map(|b| if b { "yes" } else { "NO" }).unwrap_or("-"),
            r.list_builds
        );
    }
    print!("{t}");
    std::fs::write(opts.out.join("bench.md"), &t)?;
    let machine = serde_json::json!({
        "cores": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        "cpu": std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|s| s.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())),
    });
    let json = serde_json::json!({ "machine": machine, "rows": rows });
    std::fs::write(
        opts.out.join("bench.json"),
        serde_json::to_string_pretty(&json).unwrap_or_default(),
    )?;
    Ok(rows)
}
