//! Unit tests of the simulation: the paper's lattice, thread-count and
//! save/restore bit-identity, the neighbour lists' reach, the gauges' parallel count.

use super::*;
use crate::error::Instability;
use crate::sph::neighbours::SYMMETRIC;
use crate::sph::particles::Kind;

fn coarse_tank() -> Scene {
    let mut s = Scene::builtin("tank").unwrap();
    s.set_h_over_dx(10.0).unwrap();
    s.set_t_end(0.2).unwrap();
    s
}

/// Case D on the trimmed domain (the default scene) at H/Δx = 10.
/// A force factor at which case D at H/Δx = 10 is limited by the force
/// condition at some of its first steps.
const FORCE_FACTOR: f64 = 0.05;

fn coarse_weir() -> Scene {
    let mut s = Scene::builtin("weir").unwrap();
    s.set_h_over_dx(10.0).unwrap();
    s
}

#[test]
fn particle_counts_match_the_paper_lattice() {
    let mut s = Scene::builtin("tank").unwrap();
    s.set_h_over_dx(20.0).unwrap();
    let sim = Simulation::new(s).unwrap();
    assert_eq!(sim.particles().count(Kind::Fluid), 800);
}

#[test]
fn serial_and_parallel_runs_are_bit_identical() {
    let mut a = Simulation::new(coarse_tank()).unwrap();
    let mut b = Simulation::new(coarse_tank()).unwrap();
    a.set_threads(1).unwrap();
    b.set_threads(2).unwrap();
    a.advance_to(0.05).unwrap();
    b.advance_to(0.05).unwrap();
    assert_eq!(a.particles(), b.particles());
    assert_eq!(a.steps(), b.steps());
}

/// The failure check, run by the step's last rates pass chunk by chunk,
/// reports what a scan of the whole state in index order finds first, on
/// 1 and 2 threads alike: the tank at H/Δx = 40 with CFL 3 (far beyond
/// RK4's limit) stops within 0.1 s, with failing particles in more than
/// one of the pass's chunks.
#[test]
fn a_failing_step_reports_its_first_failing_particle_on_any_thread_count() {
    let run = |threads: usize| {
        let mut s = coarse_tank();
        s.set_h_over_dx(40.0).unwrap();
        s.scheme.cfl = 3.0;
        let mut sim = Simulation::new(s).unwrap();
        sim.set_threads(threads).unwrap();
        let err = sim.advance_to(1.0).unwrap_err();
        (sim, err)
    };
    let ((a, ea), (b, eb)) = (run(1), run(2));
    assert_eq!(format!("{ea:?}"), format!("{eb:?}"));
    assert_eq!(a.particles(), b.particles());
    let Error::Unstable { t, cause } = ea else {
        panic!("expected a stop, got {ea:?}");
    };
    assert!(t > 0.0 && t < 0.1, "t = {t}");
    let bounds = passes::failure_bounds(&a.scene, a.eos, a.domain, a.dx);
    let p = &a.p;
    let failing: Vec<(usize, Instability)> = (0..p.len())
        .filter_map(|i| {
            let s = [p.x[i], p.z[i], p.u[i], p.w[i], p.rho[i]];
            bounds.of(p.kind[i], p.id[i], s).map(|c| (i, c))
        })
        .collect();
    assert_eq!(
        format!("{:?}", failing.first().map(|f| &f.1)),
        format!("{:?}", Some(cause))
    );
    // The order mattered: the failures lie in more than one chunk.
    let len = chunk_len(p.len());
    let chunks = failing.iter().map(|f| f.0 / len);
    assert!(chunks.clone().max() > chunks.min(), "failures {failing:?}");
}

/// The rates pass's vector blocks give the bits of one particle at a time
/// over a run of case D at H/Δx = 10 to 1.5 s, through steps at which
/// fluid particles have turned outflow among the sorted fluid (which the
/// blocks must leave to the per-particle loop: they have no rates).
#[test]
fn the_rates_pass_blocks_change_no_bit_with_outflow_among_the_fluid() {
    let run = |vector: bool| {
        let mut sim = Simulation::new(coarse_weir()).unwrap();
        sim.vector_rates = vector;
        let mut mixed = 0;
        while sim.time() < 1.5 {
            sim.step_until(1.5).unwrap();
            let nf = sim.grid.fluid_count().min(sim.p.len());
            mixed += sim.p.kind[..nf].contains(&Kind::Outflow) as usize;
        }
        (sim, mixed)
    };
    let ((a, mixed), (b, _)) = (run(true), run(false));
    assert!(mixed > 10, "outflow among the fluid at {mixed} steps only");
    assert_eq!(a.steps(), b.steps());
    assert_eq!(a.particles(), b.particles());
}

/// The first RK stage applied in the pass that computes its rates, with
/// the step of the limits but the force limit, and applied again from y0
/// where the force limit is shorter, gives the bits of the separate pass:
/// case D at H/Δx = 10 (with its inflow buffer), with a force factor that
/// makes the force limit bind at some steps and not at others.
#[test]
fn the_first_stage_fused_into_its_rates_pass_changes_no_bit() {
    let mut scene = coarse_weir();
    scene.scheme.force_factor = FORCE_FACTOR;
    let run = |fuse: bool| {
        let mut sim = Simulation::new(scene.clone()).unwrap();
        sim.fuse_first_stage = fuse;
        let mut bound = 0;
        while sim.time() < 0.3 {
            sim.step_until(0.3).unwrap();
            bound += (sim.last.dt_force < sim.last.dt_cfl) as usize;
        }
        (sim, bound)
    };
    let (fused, bound) = run(true);
    let (separate, _) = run(false);
    assert!(
        bound > 0 && bound < fused.steps() as usize / 2,
        "{bound} of {}",
        fused.steps()
    );
    assert_eq!(fused.steps(), separate.steps());
    assert_eq!(fused.particles(), separate.particles());
}

/// The lists cut to each neighbourhood's motion (`sort` with a reach), and
/// kept for later steps while [`Simulation::lists_cover`] allows, still
/// hold, at the end of every step, every particle within the
/// support that the rates (fluid) or the extrapolation (walls, inflow
/// buffer: fluid neighbours) read: case D at H/Δx = 10 to 0.6 s, past
/// the nappe's landing, where it runs at 2–3 m/s beside a reservoir at
/// 0.3 m/s; every step that adds or removes no particle is checked.
#[test]
fn per_neighbourhood_lists_cover_the_support_through_the_step() {
    let mut sim = Simulation::new(coarse_weir()).unwrap();
    let support2 = sim.prm.kernel.support2;
    let mut checked = 0;
    while sim.time() < 0.6 {
        sim.step_until(0.6).unwrap();
        if sim.stale {
            continue;
        }
        let p = &sim.p;
        for i in 0..p.len() {
            let reads = |j: usize| match p.kind[i] {
                Kind::Fluid => true,
                Kind::Outflow => false,
                _ => p.kind[j] == Kind::Fluid,
            };
            // A pair of fluid particles is in the first one's list, flagged
            // (a particle the step's end turned into outflow was fluid when
            // the lists were built).
            let listed = |j: usize| {
                let sym = |a: usize, b: usize| sim.nbrs.of(a).contains(&(b as u32 | SYMMETRIC));
                let plain = sim.nbrs.of(i).contains(&(j as u32));
                match (p.kind[i], p.kind[j]) {
                    (Kind::Fluid, Kind::Fluid) => sym(i.min(j), i.max(j)),
                    (Kind::Fluid, Kind::Outflow) => plain || sym(i.min(j), i.max(j)),
                    _ => plain,
                }
            };
            for j in (0..p.len()).filter(|&j| j != i && reads(j)) {
                let d2 = (p.x[i] - p.x[j]).powi(2) + (p.z[i] - p.z[j]).powi(2);
                assert!(
                    d2 >= support2 || listed(j),
                    "t = {}: {j} ({:?}) within the support of {i} ({:?}) but not in its list",
                    sim.time(),
                    p.kind[j],
                    p.kind[i]
                );
            }
        }
        checked += 1;
    }
    assert!(checked > 100, "{checked} steps checked");
    // Most of those steps kept an earlier step's lists, and some of
    // them renewed a few lists only (70 % and 5 % of 331 steps on
    // 2026-12-24).
    let kept = sim.list_reuses() as f64 / sim.steps() as f64;
    let renewed = sim.list_refreshes() as f64 / sim.steps() as f64;
    assert!(
        kept > 0.3 && renewed > 0.02,
        "{:.0} % of the steps kept their lists, {:.0} % renewed some ({} steps)",
        100.0 * kept,
        100.0 * renewed,
        sim.steps()
    );
}

/// Sorts and builds lists that may be kept, each at its full reach
/// (support + skin): built with the particles moving at 1 m/s, every
/// other one the other way (a list's reach is for the particles around
/// closing in, [`super::list_reuse::closing_speed`]), then at rest again.
fn lists_at_full_reach(sim: &mut Simulation) {
    let alternating = |(i, u): (usize, &mut f64)| *u = if i % 2 == 0 { 1.0 } else { -1.0 };
    sim.p.u.iter_mut().enumerate().for_each(alternating);
    sim.sort(Some(1.0)).unwrap();
    sim.p.u.iter_mut().for_each(|u| *u = 0.0);
}

/// Two particles in cells two columns apart are never in each other's
/// lists (they were farther apart than the cell side, which no list
/// reaches). Moved towards each other by 0.45 Δx each, less than the room
/// of lists built at their full reach (0.65 Δx), by displacements no other
/// particle in their 3 × 3 cells shares, they come within the support: the
/// check must see it from the 5 × 5 cells around.
#[test]
fn lists_are_dropped_when_particles_from_two_cells_away_close_in() {
    let mut s = Scene::builtin("tank").unwrap();
    s.set_h_over_dx(20.0).unwrap();
    let mut sim = Simulation::new(s).unwrap();
    let (dx, support) = (sim.dx, sim.prm.kernel.support());
    let cell = sim.grid.cell;
    // A fluid particle i at rest near the middle, moved to just short of
    // its cell's right side; j moved to the same height a cell side and
    // 0.05 Δx to its right, past the next cell's right side.
    let n = sim.p.len();
    let mid = |k: usize| sim.p.kind[k] == Kind::Fluid && (sim.p.z[k] - 0.25).abs() < 0.5 * dx;
    let i = (0..n).filter(|&k| mid(k)).min_by(|&a, &b| {
        let d = |k: usize| (sim.p.x[k] - 0.5).abs();
        d(a).total_cmp(&d(b))
    });
    let i = i.unwrap();
    let cell_left = |x: f64| sim.grid.origin[0] + ((x - sim.grid.origin[0]) / cell).floor() * cell;
    let xi = cell_left(sim.p.x[i]) + 0.995 * cell;
    let (zi, xj) = (sim.p.z[i], xi + cell + 0.05 * dx);
    // Each then moves towards the other by m, within its own room (skin
    // less the margin), until the pair is within the support.
    let m = 0.45 * dx;
    assert!(m <= sim.skin - SKIN_MARGIN * dx);
    let j = (0..n)
        .find(|&k| k != i && mid(k) && (sim.p.x[k] - xj).abs() < 0.6 * dx)
        .unwrap();
    let (id_i, id_j) = (sim.p.id[i], sim.p.id[j]);
    (sim.p.x[i], sim.p.x[j], sim.p.z[j]) = (xi, xj, zi);
    assert!(xj - xi > cell && xj - xi - 2.0 * m < support);
    lists_at_full_reach(&mut sim);
    let find = |id| sim.p.id.iter().position(|&k| k == id).unwrap();
    let (i, j) = (find(id_i), find(id_j));
    let (gi, gj) = (
        sim.grid.cell_coords(sim.p.x[i], 0.0).0,
        sim.grid.cell_coords(sim.p.x[j], 0.0).0,
    );
    assert_eq!(gj, gi + 2);
    assert!(sim.lists_cover(1e-6, 0.0), "lists built for reuse");
    let (lo, hi) = (i.min(j), i.max(j));
    assert!(!sim.nbrs.of(lo).contains(&(hi as u32 | SYMMETRIC)));
    sim.p.x[i] += m;
    sim.p.x[j] -= m;
    assert!((sim.p.x[j] - sim.p.x[i]) < support);
    assert!(
        !sim.lists_cover(1e-6, 0.0),
        "the pair is within the support but in no list"
    );
}

/// A partial rebuild re-bases each side's gap to the cells two away; a
/// side whose strip holds no particle becomes infinitely far, and only
/// that side: the others are still checked. In the tank with a column of
/// cells emptied, two particles of the column two to its right, in cells
/// two rows apart, brought within the support after a partial rebuild
/// must drop the lists. (Until 2026-12-25 an infinite gap on the left side
/// also marked a particle without a list, so the re-based record let such
/// a pair pass.)
#[test]
fn a_partial_rebuild_keeps_checking_the_sides_beside_an_empty_strip() {
    let mut s = Scene::builtin("tank").unwrap();
    s.set_h_over_dx(20.0).unwrap();
    let mut sim = Simulation::new(s).unwrap();
    let (dx, support, cell) = (sim.dx, sim.prm.kernel.support(), sim.grid.cell);
    let column = |sim: &Simulation, k: usize| sim.grid.cell_coords(sim.p.x[k], sim.p.z[k]).0;
    // i: a fluid particle near the middle, moved to just above its cell's
    // bottom; j moved below it, a cell side and 0.05 Δx down, past the
    // bottom of the row below. The cells two columns to their left emptied.
    let n = sim.p.len();
    let i = (0..n)
        .filter(|&k| sim.p.kind[k] == Kind::Fluid)
        .min_by(|&a, &b| {
            let d = |k: usize| (sim.p.x[k] - 0.5).abs() + (sim.p.z[k] - 0.25).abs();
            d(a).total_cmp(&d(b))
        });
    let i = i.unwrap();
    let o = sim.grid.origin[1];
    let bottom = |z: f64| o + ((z - o) / cell).floor() * cell;
    let (xi, zi) = (sim.p.x[i], bottom(sim.p.z[i]) + 0.005 * cell);
    let zj = zi - cell - 0.05 * dx;
    let j = (0..n)
        .find(|&k| {
            let near = (sim.p.z[k] - zj).abs() < 0.6 * dx && (sim.p.x[k] - xi).abs() < 0.6 * dx;
            k != i && sim.p.kind[k] == Kind::Fluid && near
        })
        .unwrap();
    let m = 0.45 * dx;
    assert!(m <= sim.skin - SKIN_MARGIN * dx && zi - zj - 2.0 * m < support);
    let (id_i, id_j) = (sim.p.id[i], sim.p.id[j]);
    (sim.p.z[i], sim.p.x[j], sim.p.z[j]) = (zi, xi, zj);
    let emptied = column(&sim, i) - 2;
    let keep: Vec<bool> = (0..n).map(|k| column(&sim, k) != emptied).collect();
    sim.p.retain(&keep);
    lists_at_full_reach(&mut sim);
    let find = |id| sim.p.id.iter().position(|&k| k == id).unwrap();
    let (i, j) = (find(id_i), find(id_j));
    let row = |k: usize| sim.grid.cell_coords(sim.p.x[k], sim.p.z[k]).1;
    assert_eq!((column(&sim, j), row(j) + 2), (emptied + 2, row(i)));
    // A partial rebuild with nothing to renew: the record re-based.
    assert!(sim.lists_cover_exactly(1e-6));
    assert!(sim.refresh_lists(1e-6, 1.0));
    assert_eq!(
        sim.built.ring[i][0],
        f64::INFINITY,
        "the left strip is empty"
    );
    sim.p.z[i] -= m;
    sim.p.z[j] += m;
    assert!(sim.p.z[i] - sim.p.z[j] < support);
    assert!(
        !sim.lists_cover(1e-6, 0.0),
        "the pair is within the support but in no list"
    );
}

/// Whenever the check keeps the lists, they hold every pair within the
/// support: lists built at their full reach in the tank (its lattice
/// jittered by up to ±0.3 Δx), then the fluid displaced by random waves in
/// x and z (amplitude up to the skin; wavelength 1 to 6 cell sides), or
/// along one axis by steps of a, 0, −a, 0 from cell column to column (row
/// to row; a from 0.6 to 1 times the skin less the margin). Each state the check keeps
/// is compared with brute force, 300 of them. Without the 3 × 3 bound the
/// test fails at the 57th state; the pairs from two cells away, which
/// these states do not bring within the support, are the test above's.
#[test]
fn kept_lists_hold_every_pair_under_random_displacements() {
    let mut s = Scene::builtin("tank").unwrap();
    s.set_h_over_dx(20.0).unwrap();
    let mut sim = Simulation::new(s).unwrap();
    let mut rnd = crate::test_util::lcg(20261218);
    // The lattice jittered by up to ±0.3 Δx (on a regular lattice two
    // particles from cells two apart are at least 4 Δx apart along the axis).
    let dx = sim.dx;
    for i in 0..sim.p.len() {
        if sim.p.kind[i] == Kind::Fluid {
            sim.p.x[i] += 0.6 * dx * (rnd() - 0.5);
            sim.p.z[i] += 0.6 * dx * (rnd() - 0.5);
        }
    }
    lists_at_full_reach(&mut sim);
    let (x0, z0) = (sim.p.x.clone(), sim.p.z.clone());
    let (cell, support2) = (sim.grid.cell, sim.prm.kernel.support2);
    let (origin, skin) = (sim.grid.origin, sim.skin);
    let kind = sim.p.kind.clone();
    let n = x0.len();
    type Shift = Box<dyn Fn(f64) -> f64>;
    let (mut kept, mut trials) = (0, 0);
    while trials < 5000 && kept < 300 {
        trials += 1;
        let wave = |rnd: &mut dyn FnMut() -> f64| -> Shift {
            let amp = skin * rnd();
            let k = std::f64::consts::TAU / (cell * (1.0 + 5.0 * rnd()));
            let phase = std::f64::consts::TAU * rnd();
            Box::new(move |s: f64| amp * (k * s + phase).sin())
        };
        let (wx, wz): (Shift, Shift) = if rnd() < 0.4 {
            (wave(&mut rnd), wave(&mut rnd))
        } else {
            let a = (skin - SKIN_MARGIN * dx) * (0.6 + 0.4 * rnd());
            let (o, turn) = (if rnd() < 0.5 { 0 } else { 1 }, (4.0 * rnd()) as usize);
            let steps = move |s: f64| {
                let k = (((s - origin[o]) / cell).max(0.0) as usize + turn) % 4;
                [a, 0.0, -a, 0.0][k]
            };
            let still: Shift = Box::new(|_| 0.0);
            if o == 0 {
                (Box::new(steps), still)
            } else {
                (still, Box::new(steps))
            }
        };
        for i in 0..n {
            if kind[i] != Kind::Fluid {
                continue; // the walls stay put
            }
            sim.p.x[i] = x0[i] + wx(x0[i]);
            sim.p.z[i] = z0[i] + wz(z0[i]);
        }
        let quick = sim.lists_cover_quickly(1e-9, sim.motion_since_build());
        let exact = sim.lists_cover_exactly(1e-9);
        assert!(exact || !quick, "the quick check alone kept the lists");
        if !exact {
            continue;
        }
        kept += 1;
        let p = &sim.p;
        for i in 0..n {
            for j in 0..n {
                let d2 = (p.x[i] - p.x[j]).powi(2) + (p.z[i] - p.z[j]).powi(2);
                let (fi, fj) = (kind[i] == Kind::Fluid, kind[j] == Kind::Fluid);
                if i == j || d2 >= support2 || !(fi || fj) || (fi && fj && j < i) {
                    continue;
                }
                let listed = if fi && fj {
                    sim.nbrs.of(i).contains(&(j as u32 | SYMMETRIC))
                } else {
                    sim.nbrs.of(i).contains(&(j as u32))
                };
                assert!(
                    listed,
                    "trial {trials}: {j} within the support of {i}, not in its list"
                );
            }
        }
    }
    assert!(
        kept >= 10,
        "the lists were kept in {kept} of {trials} trials"
    );
}

/// A state saved while the lists may be kept restores to the same lists and
/// the same decisions: case D (outflow buffer, fluid turning outflow
/// between sorts), saved at steps between full list builds, three of
/// them after partial rebuilds (the re-based record and the renewed lists
/// saved too), each restored copy run on alongside.
#[test]
fn state_saved_between_list_builds_continues_bit_exactly() {
    let mut a = Simulation::new(coarse_weir()).unwrap();
    a.advance_to(0.3).unwrap();
    let mut copies = Vec::new();
    let (mut plain, mut renewed) = (0, 0);
    for _ in 0..300 {
        a.step_until(1.0).unwrap();
        if !a.built.reusable || a.stale {
            continue;
        }
        let after_partial = a.built.refreshes > 0;
        if after_partial && renewed < 3 || !after_partial && plain < 2 {
            let b = Simulation::from_state(&a.save_state()).unwrap();
            // The same lists, and the same record to check them against.
            let lists = |s: &Simulation| {
                (0..s.p.len())
                    .map(|i| s.nbrs.padded(i).0.to_vec())
                    .collect::<Vec<_>>()
            };
            assert!(lists(&b) == lists(&a), "restored lists differ");
            let record = |s: &Simulation| {
                let r = &s.built;
                (
                    r.xr.clone(),
                    r.zr.clone(),
                    r.room2.clone(),
                    r.own2.clone(),
                    r.ring.clone(),
                    r.least,
                )
            };
            assert!(record(&b) == record(&a), "restored list record differs");
            copies.push(b);
            (plain, renewed) = (
                plain + !after_partial as u32,
                renewed + after_partial as u32,
            );
        }
        if plain == 2 && renewed == 3 {
            break;
        }
    }
    assert_eq!(
        (plain, renewed),
        (2, 3),
        "saves between builds, after partial ones"
    );
    let t = a.time() + 0.02;
    a.advance_to(t).unwrap();
    for mut b in copies {
        b.advance_to(t).unwrap();
        assert_eq!(b.particles(), a.particles());
        assert_eq!(b.steps(), a.steps());
    }
}

#[test]
fn state_round_trip_continues_bit_exactly() {
    let mut a = Simulation::new(coarse_tank()).unwrap();
    a.advance_to(0.02).unwrap();
    let bytes = a.save_state();
    let mut b = Simulation::from_state(&bytes).unwrap();
    a.advance_to(0.04).unwrap();
    b.advance_to(0.04).unwrap();
    assert_eq!(a.particles(), b.particles());
    assert!(Simulation::from_state(&bytes[..bytes.len() - 3]).is_err());
    assert!(b.restore_state(b"junk").is_err());
}

/// Restoring in place (the FMI shell's SetFMUState) continues as the run
/// that saved did.
#[test]
fn state_restored_in_place_continues_bit_exactly() {
    let mut a = Simulation::new(coarse_weir()).unwrap();
    a.advance_to(0.3).unwrap();
    let bytes = a.save_state();
    a.advance_to(0.34).unwrap();
    let (p, steps) = (a.particles().clone(), a.steps());
    a.restore_state(&bytes).unwrap();
    a.advance_to(0.34).unwrap();
    assert_eq!(a.steps(), steps);
    assert!(a.particles() == &p, "continues bit-identically");
}

/// The gauges' parallel crossing count adds, bit for bit, what the serial
/// [`gauges::crossings`] adds, for the discharge lines and both thresholds,
/// over steps in which water crosses all of them (the inflow threshold as
/// the buffer turns fluid, the weir line as the nappe forms, the outflow
/// threshold downstream).
#[test]
fn parallel_crossings_add_as_the_serial_count() {
    use crate::sph::gauges::{self, Line};
    let mut sim = Simulation::new(coarse_weir()).unwrap();
    sim.set_threads(2).unwrap();
    let threshold = |x: f64| Line {
        name: String::new(),
        x,
        z: [f64::MIN, f64::MAX],
    };
    let flowing = [Kind::Fluid, Kind::Outflow];
    let mut seen = vec![false; sim.open.lines.len() + 2];
    while sim.time() < 2.0 {
        sim.step_until(2.0).unwrap();
        // Particles injected after the step have no start position yet.
        let n = sim.p.len();
        sim.ensure_buffers(n);
        let par = sim.crossed_volumes();
        let (p, x0, rho0, dx) = (&sim.p, &sim.y0[0], sim.eos.rho0, sim.dx);
        let nl = sim.open.lines.len();
        let mut ser = vec![0.0; nl + 2];
        gauges::crossings(p, x0, rho0, dx, &sim.open.lines, &flowing, &mut ser[..nl]);
        let inflow = [threshold(sim.open.inflow.as_ref().unwrap().x)];
        let (a, b) = ser.split_at_mut(nl + 1);
        gauges::crossings(
            p,
            x0,
            rho0,
            dx,
            &inflow,
            &[Kind::Inflow, Kind::Fluid],
            &mut a[nl..],
        );
        let outflow = [threshold(sim.scene.outflow.as_ref().unwrap().x)];
        gauges::crossings(p, x0, rho0, dx, &outflow, &flowing, b);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&par), bits(&ser), "t = {}", sim.time());
        for (s, v) in seen.iter_mut().zip(&par) {
            *s |= *v != 0.0;
        }
    }
    assert!(seen.iter().all(|&s| s), "every gauge crossed: {seen:?}");
}

/// The quick list check is sufficient for the exact one: over still water
/// (the tank, where it keeps the lists in most steps) and case D (where
/// the water moves too fast for it), in every step in which it passes, the
/// exact check, particle by particle, passes too, for twice the step's dt.
#[test]
fn the_quick_list_check_keeps_lists_only_where_the_exact_one_does() {
    for (scene, t_end, least_quick) in [(coarse_tank(), 0.1, 0.8), (coarse_weir(), 0.3, 0.0)] {
        let mut sim = Simulation::new(scene).unwrap();
        let (mut quick, mut steps) = (0, 0);
        while sim.time() < t_end {
            sim.step_until(t_end).unwrap();
            steps += 1;
            let t = 2.0 * sim.last.dt;
            let motion = sim.motion_since_build();
            if sim.lists_cover_quickly(t, motion) {
                quick += 1;
                assert!(sim.lists_cover_exactly(t), "step {steps}: quick alone");
            }
        }
        assert!(
            quick as f64 >= least_quick * steps as f64,
            "quick check passed in {quick} of {steps} steps"
        );
    }
}

/// A check that finds a list the partial rebuild cannot mend (a particle
/// past its own room, or a gap to the cells two away closed, at the step's
/// end) skips that rebuild: over case D to 1 s (the nappe on the bed), at
/// each such step the partial rebuild, tried all the same, fails, and the
/// check also finds steps with short lists only, which it leaves to the
/// partial rebuild.
#[test]
fn the_partial_rebuild_is_skipped_only_where_it_would_fail() {
    let mut s = coarse_weir();
    s.set_h_over_dx(20.0).unwrap();
    let mut sim = Simulation::new(s).unwrap();
    let (mut hopeless, mut mendable) = (0, 0);
    while sim.time() < 1.0 {
        sim.step_until(1.0).unwrap();
        let t = sim.last.dt;
        if sim.lists_cover_exactly(t) {
            continue;
        }
        if sim.mendable {
            mendable += 1;
        } else {
            hopeless += 1;
            sim.mendable = true;
            assert!(!sim.refresh_lists(t, 2.0 * t), "t = {}: mended", sim.time());
        }
    }
    assert!(
        hopeless > 10 && mendable > 10,
        "{hopeless} skipped, {mendable} left to it"
    );
}

/// The phase clock partitions the steps: every phase of a step is visited,
/// and none is counted twice (their sum stays within the wall time of the
/// calls); case D at H/Δx = 10 on 1 thread, whose outflow and inflow make
/// every phase work. (How much of the calls' time the phases hold is not
/// asserted: on a loaded machine the hand-over of each step to the pool's
/// worker can take longer than the step.)
#[test]
fn phase_times_add_up_to_the_steps() {
    let mut sim = Simulation::new(coarse_weir()).unwrap();
    sim.set_threads(1).unwrap();
    sim.advance_to(0.05).unwrap();
    let before = sim.phase_times();
    let clock = std::time::Instant::now();
    for _ in 0..30 {
        sim.step_until(f64::MAX).unwrap();
    }
    let wall = clock.elapsed().as_secs_f64();
    let ph = sim.phase_times().since(&before);
    for (name, v) in ph.named() {
        assert!(v.is_finite() && v >= 0.0, "{name}: {v}");
    }
    for (name, v) in [
        ("neighbours", ph.neighbours),
        ("eos", ph.eos),
        ("packing", ph.packing),
        ("pairs", ph.pairs),
        ("rates", ph.rates),
        ("check", ph.check),
        ("open_boundaries", ph.open_boundaries),
    ] {
        assert!(v > 0.0, "{name} never timed");
    }
    assert!(
        ph.total() <= wall,
        "phases {} s over the calls' {wall} s",
        ph.total()
    );
    assert_eq!(
        sim.phase_times().since(&sim.phase_times()),
        PhaseTimes::default()
    );
}

/// Outflow-buffer particles past the buffer's far end are not removed
/// between steps (that would shift the particles' indices, and drop the
/// lists with them) but just before the next list build, with the ledger
/// balanced.
#[test]
fn spent_outflow_particles_are_removed_at_the_next_list_build() {
    let mut s = Scene::builtin("weir").unwrap();
    s.set_h_over_dx(10.0).unwrap();
    let mut sim = Simulation::new(s).unwrap();
    sim.step_until(1.0).unwrap();
    let o = sim
        .scene
        .outflow
        .clone()
        .expect("the weir scene has an outflow");
    let end = o.x + o.columns as f64 * sim.dx;
    let k = (0..sim.p.len())
        .find(|&k| sim.p.kind[k] == Kind::Fluid)
        .unwrap();
    let id = sim.p.id[k];
    (sim.p.x[k], sim.p.kind[k]) = (end + sim.dx, Kind::Outflow);
    let before = sim.ledger();
    sim.open_boundaries(1e-6);
    assert!(sim.p.id.contains(&id), "removed between steps");
    assert_eq!(sim.ledger().removed, before.removed);
    // It has moved far beyond the skin since the lists were built, so the
    // next step builds new ones.
    sim.step_until(1.0).unwrap();
    assert!(!sim.p.id.contains(&id), "still there after a list build");
    let l = sim.ledger();
    assert_eq!(l.removed, before.removed + 1);
    assert_eq!(l.created - l.removed, l.stored);
}

/// A point query sees every fluid particle within the support of its
/// point while the particles are up to their own room (2.175 Δx) from
/// where they were sorted, which is how far they may move before the lists
/// are all built anew: the tank's fluid shifted by 1.6 Δx in x and 1.3 Δx
/// in z (2.06 Δx) after the sort, the colour function at points across the
/// water against a brute-force sum over every fluid particle. Reading the
/// 3 × 3 cells around the point, as before, misses some: the test fails.
#[test]
fn point_queries_see_particles_moved_far_from_where_they_were_sorted() {
    let mut s = Scene::builtin("tank").unwrap();
    s.set_h_over_dx(20.0).unwrap();
    let mut sim = Simulation::new(s).unwrap();
    let dx = sim.dx;
    for i in 0..sim.p.len() {
        if sim.p.kind[i] == Kind::Fluid {
            sim.p.x[i] += 1.6 * dx;
            sim.p.z[i] += 1.3 * dx;
        }
    }
    assert!(!sim.stale);
    let pts: Vec<(f64, f64)> = (0..40).map(|k| (0.05 + 0.0225 * k as f64, 0.3)).collect();
    let got = sim.colour_at(&pts);
    let (k, p) = (&sim.prm.kernel, &sim.p);
    for (&(x, z), g) in pts.iter().zip(&got) {
        let want: f64 = (0..p.len())
            .filter(|&j| p.kind[j] == Kind::Fluid)
            .map(|j| {
                let r2 = (x - p.x[j]).powi(2) + (z - p.z[j]).powi(2);
                k.w(r2) * sim.eos.derived(p.rho[j], p.mass[j]).1
            })
            .sum();
        assert!(
            (g - want).abs() <= 1e-12 * want.max(1.0),
            "colour at ({x:.3}, {z:.3}): {g} against {want}"
        );
    }
}
