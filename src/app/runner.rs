//! Running a scene to its end with outputs: `series.csv`, `summary.json`,
//! VTK snapshots, progress on the terminal. Used by every CLI verb.

use crate::weir_answer::WeirAnswer;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;
use weirsph::error::{Error, Result};
use weirsph::scene::Scene;
use weirsph::simulation::Simulation;
use weirsph::sph::particles::Kind;

/// Options of one run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output folder (None: no files).
    pub out: Option<PathBuf>,
    /// Progress on stderr: a bar with ETA on a terminal, else a line every 10 %.
    pub progress: bool,
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
    /// Write VTK snapshots.
    pub snapshots: bool,
}

/// The results of a run (also written as `summary.json`).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// H/Δx.
    pub h_over_dx: f64,
    /// Δx (m).
    pub dx: f64,
    /// Whether Π_ij was on.
    pub hydrostatic_correction: bool,
    /// Whether density diffusion was on.
    pub density_diffusion: bool,
    /// Simulated end time (s).
    pub t_end: f64,
    /// t_end in t* = t sqrt(g/H).
    pub t_star_end: f64,
    /// Weir scenes: head, gauged discharge and Cd over the last window, and
    /// whether the flow had settled there (null without a weir).
    pub weir: Option<crate::weir_answer::WeirAnswer>,
    /// [E_pot(end) − E_pot(0)] / E_pot(0).
    pub e_pot_drift: f64,
    /// max over the run of max |ρ − ρ0|/ρ0 over the fluid (sampled at outputs).
    pub max_density_variation: f64,
    /// Max fluid speed at the end (m/s).
    pub max_speed_end: f64,
    /// Steps taken.
    pub steps: u64,
    /// Wall-clock time of the stepping (s).
    pub wall_s: f64,
    /// Fluid particles at the end.
    pub fluid_particles: usize,
    /// Wall particles.
    pub wall_particles: usize,
    /// All particles (fluid + wall) at the end.
    pub particles: usize,
    /// (fluid + wall) particle-steps per second.
    pub particle_steps_per_s: f64,
    /// Fluid particle-steps per second.
    pub fluid_particle_steps_per_s: f64,
    /// Ordered pairs within the support, summed over all force evaluations, per wall second.
    pub pair_interactions_per_s: f64,
    /// Mean time step (s).
    pub dt: f64,
    /// Last time step (s).
    pub dt_last: f64,
    /// Reference sound speed (m/s).
    pub c0: f64,
    /// CFL number.
    pub cfl: f64,
    /// Worker threads.
    pub threads: usize,
    /// Steps that built new neighbour lists (the others kept an earlier
    /// step's, as long as they provably held every pair within the support,
    /// or renewed only some of them).
    pub list_builds: u64,
    /// Steps that renewed only the lists that no longer held (a partial
    /// rebuild), keeping the others and the sort.
    pub list_partial_builds: u64,
    /// With `h_over_dx = "auto"`: the target and the H/Δx chosen for it (else null).
    pub auto_resolution: Option<weirsph::scene::auto_resolution::Choice>,
    /// Error message if the run stopped early (the summary is still written).
    pub error: Option<String>,
    /// Time (s) at which it stopped.
    pub t_reached: f64,
    /// The solver's error, if the run stopped early (not serialised; see `error`).
    #[serde(skip)]
    pub stop: Option<Error>,
}

pub use crate::series::Sample;

/// Takes a sample of the current state.
pub fn sample(sim: &mut Simulation) -> Sample {
    let (d, o) = sim.diagnostics_and_outputs();
    Sample {
        d,
        o,
        ledger: sim.ledger(),
        fluid_volume: sim.fluid_volume(),
    }
}

fn csv_header(scene: &Scene, lines: &[String]) -> String {
    let mut h = String::from(
        "t,t_star,e_pot,e_kin,max_density_variation,max_speed,max_z,fluid_particles,wall_particles,dt,steps,\
         weir_head,upstream_level,weir_discharge,inflow_discharge,outflow_discharge,fluid_volume,created,removed,stored,reservoir_head",
    );
    for l in lines.iter().filter(|l| l.as_str() != "weir") {
        h.push(',');
        h.push_str(l);
    }
    for p in &scene.probe {
        h.push(',');
        h.push_str(&p.name);
    }
    h
}

fn csv_row(s: &Sample, t_scale: f64, dt: f64, has_weir: bool) -> String {
    let d = &s.d;
    let o = &s.o;
    let mut r = format!(
        "{:.6},{:.5},{:.9e},{:.6e},{:.6e},{:.6e},{:.6},{},{},{:.6e},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6e},{},{},{},{:.6}",
        d.t,
        d.t / t_scale,
        d.e_pot,
        d.e_kin,
        d.max_density_variation,
        d.max_speed,
        d.max_z,
        d.fluid_particles,
        d.wall_particles,
        dt,
        d.steps,
        o.weir_head,
        o.upstream_level,
        o.weir_discharge,
        o.inflow_discharge,
        o.outflow_discharge,
        s.fluid_volume,
        s.ledger.created,
        s.ledger.removed,
        s.ledger.stored,
        o.reservoir_head
    );
    let skip = usize::from(has_weir);
    for v in o.line_discharges.iter().skip(skip) {
        r.push_str(&format!(",{v:.6}"));
    }
    for v in &d.probes {
        r.push_str(&format!(",{v:.6}"));
    }
    r
}

/// Writes a VTK snapshot of the current state.
pub fn write_snapshot(sim: &mut Simulation, path: &Path) -> Result<()> {
    sim.evaluate_fields()?;
    let p = sim.particles();
    let kind: Vec<f64> = p.kind.iter().map(|k| *k as u8 as f64).collect();
    let pres = sim.pressures().to_vec();
    let fields = [
        ("kind", kind),
        ("pressure", pres),
        ("density", p.rho.clone()),
        ("u", p.u.clone()),
        ("w", p.w.clone()),
    ];
    weirsph::io::vtp::write_points(path, &p.x, &p.z, &fields)
        .map_err(|e| Error::Io(format!("{}: {e}", path.display())))
}

/// How [`Progress`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ProgressMode {
    /// Nothing.
    Off,
    /// A bar redrawn in place with `\r` (stderr is a terminal).
    Bar,
    /// A plain line at every 10 % (stderr is a log file or a pipe).
    Lines,
}

/// Progress of a run on stderr: a bar with ETA redrawn in place when stderr
/// is a terminal, otherwise a plain line every 10 %, so that logs and pipes
/// get no `\r` frames.
pub(crate) struct Progress {
    /// Printed before each frame or line (the scene, the case).
    label: String,
    start: Instant,
    mode: ProgressMode,
    /// Elapsed seconds at the last bar drawn (the bar is redrawn at most
    /// every 0.5 s).
    last_draw: Option<f64>,
    /// The next tenth of the run that gets a line in `Lines` mode.
    next_tenth: u32,
}

impl Progress {
    /// A bar if `enabled` and stderr is a terminal, lines if `enabled` and
    /// it is not, else nothing.
    pub(crate) fn new(label: &str, enabled: bool) -> Self {
        use std::io::IsTerminal;
        let mode = match (enabled, std::io::stderr().is_terminal()) {
            (false, _) => ProgressMode::Off,
            (true, true) => ProgressMode::Bar,
            (true, false) => ProgressMode::Lines,
        };
        Self::with_mode(label, mode)
    }

    /// Progress reported in `mode`.
    pub(crate) fn with_mode(label: &str, mode: ProgressMode) -> Self {
        Progress {
            label: label.to_string(),
            start: Instant::now(),
            mode,
            last_draw: None,
            next_tenth: 1,
        }
    }

    /// Reports simulated time `t` of `t_end` after `steps` steps.
    pub(crate) fn update(&mut self, t: f64, t_end: f64, steps: u64) {
        let el = self.start.elapsed().as_secs_f64();
        if let Some(f) = self.frame(t, t_end, steps, el) {
            let mut e = std::io::stderr().lock();
            let _ = match self.mode {
                ProgressMode::Bar => write!(e, "{f}"),
                _ => writeln!(e, "{f}"),
            };
            let _ = e.flush();
        }
    }

    /// What to print at `t` (`el` seconds of wall time after the start), if
    /// anything: a `\r` bar frame, or a line without its newline.
    fn frame(&mut self, t: f64, t_end: f64, steps: u64, el: f64) -> Option<String> {
        let frac = if t_end > 0.0 {
            (t / t_end).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let eta = if frac > 0.0 {
            el * (1.0 - frac) / frac
        } else {
            0.0
        };
        let at = format!(
            "{:5.1}%  t = {t:.3}/{t_end:.3} s  steps {steps}  elapsed {el:.0}s  ETA {eta:.0}s",
            100.0 * frac
        );
        match self.mode {
            ProgressMode::Off => None,
            ProgressMode::Bar => {
                if self.last_draw.is_some_and(|l| el - l < 0.5) {
                    return None;
                }
                self.last_draw = Some(el);
                let w = 30;
                let fill = (frac * w as f64) as usize;
                Some(format!(
                    "\r{} [{}{}] {at}   ",
                    self.label,
                    "#".repeat(fill),
                    " ".repeat(w - fill)
                ))
            }
            ProgressMode::Lines => {
                let tenths = (frac * 10.0 + 1e-9).floor() as u32;
                if tenths < self.next_tenth {
                    return None;
                }
                self.next_tenth = tenths + 1;
                Some(format!("{}: {at}", self.label))
            }
        }
    }

    /// Ends the bar's line.
    pub(crate) fn finish(&self) {
        if self.mode == ProgressMode::Bar && self.last_draw.is_some() {
            eprintln!();
        }
    }
}

/// The weir chart of a run: head and gauged discharge against time, with
/// the inflow and (12)'s head for it marked, and the answer's window.
fn write_weir_chart(
    scene: &Scene,
    series: &[Sample],
    answer: &WeirAnswer,
    path: &Path,
) -> Result<()> {
    use crate::plot::{Chart, Series, Style, PALETTE};
    let Some(w) = &scene.weir else { return Ok(()) };
    let t: Vec<f64> = series.iter().map(|s| s.d.t).collect();
    let t_end = t.last().copied().unwrap_or(0.0);
    let mut c = Chart::new(
        &format!(
            "{}: head and discharge, Cd {:+.1} % vs (12)",
            scene.name,
            100.0 * answer.cd_error,
        ),
        "t (s)",
        "head (m), discharge per width (m2/s)",
    );
    let col = |f: fn(&Sample) -> f64| series.iter().map(f).collect::<Vec<f64>>();
    c.add(Series::new(
        "weir head",
        t.clone(),
        col(|s| s.o.weir_head),
        PALETTE[0],
        Style::Line { width: 2 },
    ));
    c.add(Series::new(
        "weir discharge (gauge)",
        t.clone(),
        col(|s| s.o.weir_discharge),
        PALETTE[1],
        Style::Line { width: 2 },
    ));
    if let Some(f) = &scene.inflow {
        let h_law = weirsph::scene::rehbock_head(scene.physics.g, w.height, f.q);
        c.add(Series::new(
            &format!("head of (12) for the inflow: {h_law:.4} m"),
            vec![0.0, t_end],
            vec![h_law; 2],
            PALETTE[0],
            Style::Dashed { width: 1 },
        ));
        c.add(Series::new(
            &format!("inflow q = {:.4} m2/s", f.q),
            vec![0.0, t_end],
            vec![f.q; 2],
            PALETTE[1],
            Style::Dashed { width: 1 },
        ));
    }
    for (label, v) in [
        ("answer: window means", answer.head),
        ("", answer.discharge),
    ] {
        c.add(Series::new(
            label,
            answer.window.to_vec(),
            vec![v; 2],
            PALETTE[2],
            Style::LineMarkers {
                width: 3,
                radius: 3,
            },
        ));
    }
    c.save(path)
        .map_err(|e| Error::Io(format!("{}: {e}", path.display())))
}

/// The charts of a run: for a weir scene its head and discharge against
/// time ([`write_weir_chart`]), otherwise the E_pot drift against t* (the
/// paper's Fig. 3); and the final particles coloured by p/(ρ0 g H).
fn write_run_charts(
    scene: &Scene,
    sim: &mut Simulation,
    series: &[Sample],
    answer: Option<&WeirAnswer>,
    dir: &Path,
) -> Result<()> {
    use crate::plot::{Chart, Series, Style, PALETTE};
    if let Some(a) = answer {
        write_weir_chart(scene, series, a, &dir.join("weir_head_discharge.png"))?;
        return particles_chart(scene, sim, dir);
    }
    let e0 = series.first().map(|d| d.d.e_pot).unwrap_or(1.0);
    let (x, y): (Vec<f64>, Vec<f64>) = series
        .iter()
        .map(|d| (d.d.t / scene.t_scale(), (d.d.e_pot - e0) / e0))
        .unzip();
    let mut c = Chart::new(
        &format!("{}: potential-energy drift", scene.name),
        "t* = t sqrt(g/H)",
        "[E_pot(t) - E_pot(0)] / E_pot(0)",
    );
    c.add(Series::new(
        "E_pot drift",
        x,
        y,
        PALETTE[0],
        Style::Line { width: 2 },
    ));
    let path = dir.join("e_pot_drift.png");
    c.save(&path)
        .map_err(|e| Error::Io(format!("{}: {e}", path.display())))?;
    particles_chart(scene, sim, dir)
}

/// The final particles: the fluid coloured by p/(ρ0 g H), the walls and
/// buffers grey.
fn particles_chart(scene: &Scene, sim: &mut Simulation, dir: &Path) -> Result<()> {
    let rho_g_h = scene.physics.rho0 * scene.physics.g * scene.resolution.reference_depth;
    let title = format!("{} at t = {:.3} s, p/(rho0 g H)", scene.name, sim.time());
    crate::plot::particle_figure::fluid_pressure_png(
        sim,
        rho_g_h,
        &title,
        &dir.join("particles_final.png"),
    )
}

/// Runs a scene to its end time and writes the outputs.
pub fn run(scene: Scene, opts: &RunOptions) -> Result<(Summary, Vec<Sample>)> {
    let t_end = scene.t_end();
    let t_scale = scene.t_scale();
    let out_every = scene
        .time
        .output_interval
        .unwrap_or(t_end / 200.0)
        .min(t_end);
    let snap_every = scene.time.snapshot_interval.unwrap_or(0.0);
    let auto_resolution = scene.auto_resolution()?;
    if let (Some(c), true) = (&auto_resolution, opts.progress) {
        eprintln!(
            "resolution auto: H/dx = {} (measured |Cd error| {:.1} % <= target {:.1} %, {:.0} s wall in the table)",
            c.h_over_dx,
            100.0 * c.cd_error,
            100.0 * c.target_cd_error,
            c.wall_s
        );
    }
    let mut sim = Simulation::new(scene.clone())?;
    if let Some(n) = opts.threads {
        sim.set_threads(n)?;
    }
    if let Some(dir) = &opts.out {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io(format!("{}: {e}", dir.display())))?;
    }
    let mut series = Vec::new();
    let d0 = sample(&mut sim);
    let has_weir = scene.weir.is_some();
    series.push(d0.clone());
    let mut csv = String::new();
    csv.push_str(&csv_header(&scene, &sim.line_names()));
    csv.push('\n');
    csv.push_str(&csv_row(&d0, t_scale, 0.0, has_weir));
    csv.push('\n');
    let mut snap_k = 0;
    if opts.snapshots {
        if let Some(dir) = &opts.out {
            write_snapshot(
                &mut sim,
                &dir.join(format!("{}_{snap_k:04}.vtp", scene.name)),
            )?;
            snap_k += 1;
        }
    }
    let mut next_out = out_every;
    let mut next_snap = if snap_every > 0.0 {
        snap_every
    } else {
        f64::INFINITY
    };
    let mut prog = Progress::new(&scene.name, opts.progress);
    let start = Instant::now();
    let mut max_dev = d0.d.max_density_variation;
    let mut error = None;
    let mut steps_since = 0u64;
    while sim.time() < t_end * (1.0 - 1e-12) {
        let target = next_out.min(t_end);
        match sim.step_until(target) {
            Ok(_) => steps_since += 1,
            Err(e) => {
                error = Some(e);
                break;
            }
        }
        prog.update(sim.time(), t_end, sim.steps());
        if sim.time() >= target {
            let d = sample(&mut sim);
            max_dev = max_dev.max(d.d.max_density_variation);
            let mean_dt = if steps_since > 0 {
                out_every / steps_since as f64
            } else {
                0.0
            };
            steps_since = 0;
            csv.push_str(&csv_row(&d, t_scale, mean_dt, has_weir));
            csv.push('\n');
            series.push(d);
            next_out = (next_out + out_every).min(t_end);
            if sim.time() >= next_snap * (1.0 - 1e-9) {
                if let (true, Some(dir)) = (opts.snapshots, &opts.out) {
                    write_snapshot(
                        &mut sim,
                        &dir.join(format!("{}_{snap_k:04}.vtp", scene.name)),
                    )?;
                    snap_k += 1;
                }
                next_snap += snap_every;
            }
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    prog.finish();
    let mut sim = sim;
    let dl = sample(&mut sim);
    if series.last().map(|d| d.d.t) != Some(dl.d.t) {
        series.push(dl.clone());
    }
    if let Some(dir) = &opts.out {
        if opts.snapshots {
            write_snapshot(
                &mut sim,
                &dir.join(format!("{}_{snap_k:04}.vtp", scene.name)),
            )?;
        }
        std::fs::write(dir.join("series.csv"), &csv)?;
    }
    let n_all = sim.particles().len();
    let steps = sim.steps().max(1);
    let fluid = sim.particles().count(Kind::Fluid);
    let weir = scene.weir.as_ref().map(|w| {
        crate::weir_answer::answer(
            &series,
            crate::weir_answer::SETTLE_WINDOW,
            w.height,
            scene.physics.g,
            scene.outflow.is_some(),
        )
        .at_spacing(sim.dx())
    });
    let summary = Summary {
        scene: scene.name.clone(),
        weir,
        h_over_dx: scene.resolution.reference_depth / sim.dx(),
        dx: sim.dx(),
        hydrostatic_correction: scene.scheme.hydrostatic_correction,
        density_diffusion: scene.scheme.density_diffusion,
        t_end,
        t_star_end: t_end / t_scale,
        e_pot_drift: (dl.d.e_pot - d0.d.e_pot) / d0.d.e_pot,
        max_density_variation: max_dev.max(dl.d.max_density_variation),
        max_speed_end: dl.d.max_speed,
        steps: sim.steps(),
        wall_s,
        fluid_particles: fluid,
        wall_particles: n_all - fluid,
        particles: n_all,
        particle_steps_per_s: n_all as f64 * steps as f64 / wall_s,
        fluid_particle_steps_per_s: fluid as f64 * steps as f64 / wall_s,
        pair_interactions_per_s: sim.total_pairs() as f64 / wall_s,
        dt: sim.time() / steps as f64,
        dt_last: sim.last_step().dt,
        c0: sim.c0(),
        cfl: scene.scheme.cfl,
        threads: sim.threads(),
        list_builds: sim.steps() - sim.list_reuses() - sim.list_refreshes(),
        list_partial_builds: sim.list_refreshes(),
        auto_resolution,
        error: error.as_ref().map(|e| e.to_string()),
        t_reached: sim.time(),
        stop: error,
    };
    if let Some(dir) = &opts.out {
        write_run_charts(&scene, &mut sim, &series, summary.weir.as_ref(), dir)?;
        let json = serde_json::to_string_pretty(&summary).map_err(|e| Error::Io(e.to_string()))?;
        std::fs::write(dir.join("summary.json"), json)?;
    }
    Ok((summary, series))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Frames of a run from 0 to 3 s in steps of `dt`, one step per 0.1 s wall.
    fn frames(mode: ProgressMode, dt: f64) -> Vec<String> {
        let mut p = Progress::with_mode("weir", mode);
        let mut out = Vec::new();
        let mut k = 0u64;
        loop {
            let t = (k as f64 * dt).min(3.0);
            out.extend(p.frame(t, 3.0, k, 0.1 * k as f64));
            if t >= 3.0 {
                return out;
            }
            k += 1;
        }
    }

    #[test]
    fn lines_every_tenth_without_carriage_returns() {
        let f = frames(ProgressMode::Lines, 0.01);
        assert_eq!(f.len(), 10, "{f:#?}");
        for (i, l) in f.iter().enumerate() {
            assert!(!l.contains('\r') && !l.contains('\n'), "{l:?}");
            assert!(l.starts_with("weir: "), "{l}");
            assert!(
                l.contains(&format!("{:5.1}%", 10.0 * (i + 1) as f64)),
                "{l}"
            );
        }
        // A coarse run skips tenths, it does not repeat lines.
        let f = frames(ProgressMode::Lines, 0.7);
        assert_eq!(f.len(), 5, "{f:#?}");
        assert!(f.last().unwrap().contains("100.0%"));
    }

    #[test]
    fn bar_redraws_in_place_at_most_twice_a_second() {
        let f = frames(ProgressMode::Bar, 0.01);
        // 300 steps over 30 s of wall time: a frame every 0.5 s.
        assert!((59..=62).contains(&f.len()), "{}", f.len());
        assert!(f.iter().all(|l| l.starts_with("\rweir [")));
        assert!(frames(ProgressMode::Off, 0.01).is_empty());
    }
}
