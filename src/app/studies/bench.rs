//! `weirsph bench`: speed of named cases, measured in one process so that
//! ratios (1 vs 2 threads, resolution against resolution) are comparable on
//! a shared machine.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;
use weirsph::error::Result;
use weirsph::scene::Scene;
use weirsph::simulation::{PhaseTimes, Simulation, PHASE_NAMES};
use weirsph::sph::particles::Particles;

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
    /// Timed runs per case and thread count, the thread counts alternated
    /// (their order reversed every other round): each row then reports the
    /// least wall time (the one least disturbed by whatever else the
    /// machine runs) and the median.
    pub repeat: usize,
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
            repeat: 1,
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
    /// Wall time of the timed steps (s), neighbour search included; the
    /// least of the runs when there are several (`bench --repeat`), and
    /// every rate below is from it.
    pub wall_s: f64,
    /// Timed runs (`bench --repeat`).
    pub repeats: usize,
    /// The median wall time of the runs (s).
    pub wall_s_median: f64,
    /// Each run's wall time (s), in the order they ran.
    pub wall_s_runs: Vec<f64>,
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
    /// Speed-up over the 1-thread row of the same case (if timed): the
    /// ratio of the least wall times.
    pub speedup: Option<f64>,
    /// Whether the state after the timed steps is bit-identical to the
    /// 1-thread run's (in every run).
    pub identical_to_1_thread: Option<bool>,
    /// Peak resident memory of the process so far, per particle (bytes).
    pub peak_rss_bytes_per_particle: Option<f64>,
    /// Timed steps that built new neighbour lists (the others kept an
    /// earlier step's, or renewed only some of them).
    pub list_builds: u64,
    /// Timed steps that renewed only the lists that no longer held.
    pub list_partial_builds: u64,
    /// Where the wall time of the run reported (the least) went, by phase
    /// of the step (s; [`PhaseTimes`]): they add up to the time inside the
    /// steps, a little under `wall_s`.
    pub phases_s: PhaseTimes,
}

fn peak_rss_bytes() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// One timed run of a case at one thread count.
struct Timed {
    wall: f64,
    t0: f64,
    particles: usize,
    fluid: usize,
    psteps: u64,
    simulated: f64,
    pairs: f64,
    builds: u64,
    partial: u64,
    phases: PhaseTimes,
}

/// Times `steps` steps of a case on `threads` threads, from `start` (a
/// saved state) or from the scene's start; returns the timing and the
/// particles at the end.
fn time_once(
    scene: &Scene,
    start: Option<&Vec<u8>>,
    threads: usize,
    steps: u64,
) -> Result<(Timed, Particles)> {
    let mut sim = match start {
        Some(bytes) => Simulation::from_state(bytes)?,
        None => Simulation::new(scene.clone())?,
    };
    sim.set_threads(threads)?;
    let t0 = sim.time();
    let particles = sim.particles().len();
    let fluid = sim.particles().count(weirsph::sph::particles::Kind::Fluid);
    let pairs0 = sim.total_pairs();
    let (reuses0, partial0) = (sim.list_reuses(), sim.list_refreshes());
    let phases0 = sim.phase_times();
    let clock = Instant::now();
    let mut psteps = 0u64;
    for _ in 0..steps {
        psteps += sim.particles().len() as u64;
        sim.step_until(f64::MAX)?;
    }
    let wall = clock.elapsed().as_secs_f64();
    let timed = Timed {
        wall,
        t0,
        particles,
        fluid,
        psteps,
        simulated: sim.time() - t0,
        pairs: (sim.total_pairs() - pairs0) as f64,
        builds: steps - (sim.list_reuses() - reuses0) - (sim.list_refreshes() - partial0),
        partial: sim.list_refreshes() - partial0,
        phases: sim.phase_times().since(&phases0),
    };
    Ok((timed, sim.particles().clone()))
}

/// The median of `v` (not empty).
fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let m = s.len() / 2;
    if s.len() % 2 == 1 {
        s[m]
    } else {
        0.5 * (s[m - 1] + s[m])
    }
}

/// Runs the benchmark, prints a table and writes `bench.json`.
pub fn run(opts: &BenchOptions) -> Result<Vec<BenchRow>> {
    std::fs::create_dir_all(&opts.out)?;
    let repeat = opts.repeat.max(1);
    let mut rows: Vec<BenchRow> = Vec::new();
    for (name, n) in &opts.cases {
        let mut scene = Scene::builtin(name)?;
        scene.set_h_over_dx(*n)?;
        let t_end = scene.t_end();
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
        // Each thread count's runs, the counts alternated round by round.
        let mut runs: Vec<Vec<Timed>> = opts.threads.iter().map(|_| Vec::new()).collect();
        let mut reference: Option<Particles> = None;
        let mut identical: Vec<bool> = vec![true; opts.threads.len()];
        for round in 0..repeat {
            let mut order: Vec<usize> = (0..opts.threads.len()).collect();
            if round % 2 == 1 {
                order.reverse();
            }
            for k in order {
                let th = opts.threads[k];
                eprintln!(
                    "bench {name} H/dx={n}, {th} thread(s), {} steps{}",
                    opts.steps,
                    if repeat > 1 {
                        format!(", run {} of {repeat}", round + 1)
                    } else {
                        String::new()
                    }
                );
                // Every run is compared with the first, the 1-thread one
                // (the first round runs the counts in their order, 1
                // first); only its particles are kept, so the peak memory
                // reported does not grow with the runs.
                let (run, end) = time_once(&scene, start_state.as_ref(), th, opts.steps)?;
                match &reference {
                    None => reference = Some(end),
                    Some(p) => identical[k] &= *p == end,
                }
                runs[k].push(run);
            }
        }
        let least = |k: usize| runs[k].iter().map(|r| r.wall).fold(f64::INFINITY, f64::min);
        let one = opts.threads.iter().position(|&t| t == 1);
        for (k, &th) in opts.threads.iter().enumerate() {
            let r = &runs[k][0];
            let walls: Vec<f64> = runs[k].iter().map(|r| r.wall).collect();
            // The least run: its wall time and phases are the row's.
            let fastest = runs[k]
                .iter()
                .min_by(|a, b| a.wall.total_cmp(&b.wall))
                .unwrap_or(r);
            let wall = fastest.wall;
            let (speedup, same) = match one {
                Some(o) => (Some(least(o) / wall), Some(identical[k] && identical[o])),
                None => (None, None),
            };
            rows.push(BenchRow {
                scene: name.clone(),
                h_over_dx: *n,
                from_s: r.t0,
                threads: th,
                particles: r.particles,
                fluid_particles: r.fluid,
                steps: opts.steps,
                dt: r.simulated / opts.steps as f64,
                wall_s: wall,
                repeats: walls.len(),
                wall_s_median: median(&walls),
                wall_s_runs: walls,
                particle_steps_per_s: r.psteps as f64 / wall,
                pair_interactions_per_s: r.pairs / wall,
                wall_per_simulated_s: wall / r.simulated,
                projected_full_run_s: wall / r.simulated * t_end,
                ns_per_particle_step: wall / r.psteps as f64 * 1e9,
                speedup,
                identical_to_1_thread: same,
                peak_rss_bytes_per_particle: peak_rss_bytes().map(|b| b / r.particles as f64),
                list_builds: r.builds,
                list_partial_builds: r.partial,
                phases_s: fastest.phases,
            });
        }
    }
    let mut t = String::new();
    if repeat > 1 {
        let _ = writeln!(
            t,
            "Each row: the least of {repeat} runs, the thread counts alternated (every run's wall time and the median in bench.json).\n"
        );
    }
    let _ = writeln!(t, "| case | threads | particles | steps | dt (s) | wall (s) | particle-steps/s | pairs/s | wall s / sim s | full run (s, projected) | ns / particle-step | speed-up | identical | list builds | partial builds |");
    let _ = writeln!(
        t,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in &rows {
        let _ = writeln!(
            t,
            "| {} H/dx={}{} | {} | {} | {} | {:.2e} | {:.2} | {:.2} M | {:.1} M | {:.1} | {:.0} | {:.0} | {} | {} | {} | {} |",
            r.scene,
            r.h_over_dx,
            from_label(r.from_s),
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
            r.list_builds,
            r.list_partial_builds
        );
    }
    phase_table(&mut t, &rows);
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

/// " from t = … s" after a case's name when its steps start later than the
/// scene's start.
fn from_label(from_s: f64) -> String {
    if from_s > 0.0 {
        format!(" from t = {from_s} s")
    } else {
        String::new()
    }
}

/// The table of where each row's time went: each phase's seconds and its
/// share of the steps' time, and, for a row of several threads, its
/// speed-up over the 1-thread row of the same case, phase by phase.
fn phase_table(t: &mut String, rows: &[BenchRow]) {
    let _ = writeln!(
        t,
        "\nWhere the time went, by phase: seconds (share of the steps' time; speed-up over 1 thread)\n"
    );
    let _ = writeln!(
        t,
        "| case | threads | {} | in the steps |",
        PHASE_NAMES.join(" | ")
    );
    let _ = writeln!(t, "|---|---|{}---|", "---|".repeat(PHASE_NAMES.len()));
    for r in rows {
        let one = rows.iter().find(|o| {
            o.threads == 1 && o.scene == r.scene && o.h_over_dx == r.h_over_dx && r.threads != 1
        });
        let total = r.phases_s.total();
        let base = one.map(|o| o.phases_s.named());
        let cells: Vec<String> = r
            .phases_s
            .named()
            .iter()
            .enumerate()
            .map(|(k, &(_, v))| {
                let share = if total > 0.0 { 100.0 * v / total } else { 0.0 };
                match base.map(|b| b[k].1) {
                    Some(v1) if v > 0.0 => format!("{v:.3} ({share:.0} %; {:.2}×)", v1 / v),
                    _ => format!("{v:.3} ({share:.0} %)"),
                }
            })
            .collect();
        let _ = writeln!(
            t,
            "| {} H/dx={}{} | {} | {} | {:.3} |",
            r.scene,
            r.h_over_dx,
            from_label(r.from_s),
            r.threads,
            cells.join(" | "),
            total
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With several runs, a row reports the least of its runs, the speed-up
    /// is the ratio of the least times, and every run gives the same bits.
    #[test]
    fn repeated_runs_report_the_least_and_the_median() {
        let out = std::env::temp_dir().join(format!("weirsph-bench-repeat-{}", std::process::id()));
        let opts = BenchOptions {
            out: out.clone(),
            steps: 3,
            cases: vec![("tank".into(), 10.0)],
            threads: vec![1, 2],
            from: 0.0,
            repeat: 3,
        };
        let rows = run(&opts).unwrap();
        assert_eq!(rows.len(), 2);
        for r in &rows {
            assert_eq!(r.repeats, 3);
            assert_eq!(r.wall_s_runs.len(), 3);
            let least = r.wall_s_runs.iter().copied().fold(f64::INFINITY, f64::min);
            let most = r.wall_s_runs.iter().copied().fold(0.0, f64::max);
            assert_eq!(r.wall_s, least);
            assert!(least <= r.wall_s_median && r.wall_s_median <= most);
            assert_eq!(r.identical_to_1_thread, Some(true));
            let psteps = r.particle_steps_per_s * r.wall_s;
            assert!((psteps - (r.particles as f64 * 3.0)).abs() < 1e-6 * psteps);
            // The phases are those of the reported (least) run: inside its
            // wall time, with the pair pass timed.
            assert!(
                r.phases_s.total() <= r.wall_s,
                "{:?} over {}",
                r.phases_s,
                r.wall_s
            );
            assert!(r.phases_s.pairs > 0.0);
        }
        assert_eq!(rows[1].speedup, Some(rows[0].wall_s / rows[1].wall_s));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap())
                .unwrap();
        assert_eq!(json["rows"][1]["wall_s_runs"].as_array().unwrap().len(), 3);
        for name in PHASE_NAMES {
            assert!(
                json["rows"][0]["phases_s"][name].as_f64().is_some(),
                "{name}"
            );
        }
        let md = std::fs::read_to_string(out.join("bench.md")).unwrap();
        assert!(md.contains("Where the time went, by phase"));
        let _ = std::fs::remove_dir_all(&out);
    }
}
