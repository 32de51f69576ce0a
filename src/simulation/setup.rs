//! [`Simulation::new`]: a scene's particles (walls, fluid blocks with their
//! start velocity and hydrostatic density, the inflow buffer), the
//! discharge lines and the neighbour grid, checked before the first step.

use super::{build_pool, Open, PhaseTimes, Simulation, StepInfo, SKIN};
use crate::error::Result;
use crate::scene::Scene;
use crate::sph::colagrossi2003_kernel::Kernel;
use crate::sph::gauges::Line;
use crate::sph::mahdavi2015_walls as walls;
use crate::sph::monaghan1994_eos::Eos;
use crate::sph::neighbours::{CellGrid, NeighbourList};
use crate::sph::open_boundaries::InflowState;
use crate::sph::operators::{Derived, Packed, Params, Partial};
use crate::sph::particles::{Kind, Particles};

impl Simulation {
    /// Builds the particles of a scene (already validated by the parser;
    /// validated again here). A scene over its particle budget
    /// (`scheme.max_particles`, [`Scene::check_particle_budget`]) is
    /// refused before anything is allocated.
    pub fn new(scene: Scene) -> Result<Simulation> {
        scene.validate()?;
        scene.check_particle_budget()?;
        let dx = scene.dx();
        let s = &scene.scheme;
        let ph = &scene.physics;
        let c0 = scene.c0();
        let eos = Eos::new(ph.rho0, c0, ph.gamma);
        let kernel = Kernel::new(dx, s.kappa);
        let r0 = s.repulsion_radius * dx;
        let prm = Params {
            kernel,
            eos,
            g: ph.g,
            hydrostatic_correction: s.hydrostatic_correction,
            density_diffusion: s.density_diffusion,
            repulsion: s.wall_repulsion,
            repulsion_r0: r0,
            repulsion_a: s.repulsion_strength * c0 * c0 / r0,
        };
        let support = kernel.support();
        let domain = scene.domain_box();
        let mut p = Particles::default();
        let mass = ph.rho0 * dx * dx;
        let mut id = 0u64;
        // Wall ids are 0.. in generation order: the repulsion normals by id.
        let mut wall_normal: Vec<[f64; 2]> = Vec::new();
        // Wall nodes farther than the support from the domain never meet fluid.
        let reach = support + dx;
        for n in walls::generate(&scene.wall, dx, s.wall_layers, s.wall_offset) {
            if n.x < domain[0][0] - reach
                || n.x > domain[0][1] + reach
                || n.z < domain[1][0] - reach
                || n.z > domain[1][1] + reach
            {
                continue;
            }
            let kind = if n.first { Kind::WallFirst } else { Kind::Wall };
            p.push(n.x, n.z, 0.0, 0.0, ph.rho0, n.weight * mass, kind, id);
            wall_normal.push(n.normal);
            id += 1;
        }
        let q_law = scene
            .weir
            .as_ref()
            .filter(|w| w.start == "discharge_law")
            .map(|w| crate::scene::rehbock_discharge(ph.g, w.height, w.design_head));
        for f in &scene.fluid {
            let surface = f.surface.unwrap_or(f.z[1]);
            // Discharge-law start (§4): upstream blocks move at q/depth.
            // With an inflow the block moves uniformly; a closed reservoir
            // (no inflow) starts with the potential flow of a horizontal
            // surface falling at q/L: u = q ξ/(L D), w = −q ζ/(L D), with ξ
            // from the upstream end, ζ above the bed (zero at the closed
            // wall and the bed, the surface falling uniformly).
            let mut field: Option<(f64, f64, f64)> = None;
            if let (Some(q), Some(w)) = (q_law, &scene.weir) {
                if f.x[1] <= w.crest_x + 1e-9 {
                    let depth = surface - w.bed_z;
                    field = Some(if scene.inflow.is_some() {
                        (q / depth, 0.0, w.bed_z)
                    } else {
                        let k = q / ((w.crest_x - f.x[0]) * depth);
                        (0.0, k, w.bed_z)
                    });
                }
            }
            let velocity = |x: f64, z: f64| match field {
                None => f.velocity,
                Some((u, k, bed)) => [u + k * (x - f.x[0]), -k * (z - bed)],
            };
            let nx = ((f.x[1] - f.x[0]) / dx + 1e-9).floor() as i64;
            let nz = ((f.z[1] - f.z[0]) / dx + 1e-9).floor() as i64;
            for j in 0..nz {
                let z = f.z[0] + (j as f64 + 0.5) * dx;
                for i in 0..nx {
                    let x = f.x[0] + (i as f64 + 0.5) * dx;
                    if walls::inside_any(&scene.wall, x, z, 0.25 * dx) {
                        continue;
                    }
                    let rho = eos.density(ph.rho0 * ph.g * (surface - z).max(0.0));
                    let vel = velocity(x, z);
                    p.push(x, z, vel[0], vel[1], rho, mass, Kind::Fluid, id);
                    id += 1;
                }
            }
        }
        if p.count(Kind::Fluid) == 0 {
            return Err(crate::error::scene_err(
                "fluid",
                "no fluid particle fits outside the walls",
            ));
        }
        let bound = s.max_density_deviation;
        if let Some(worst) = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| (p.rho[i] - ph.rho0).abs() / ph.rho0)
            .reduce(f64::max)
        {
            if worst > bound {
                return Err(crate::error::scene_err(
                    "physics.c0",
                    format!(
                        "c0 = {c0:.3} m/s is too small: the initial hydrostatic compression ({:.1} %) already exceeds scheme.max_density_deviation ({:.1} %)",
                        100.0 * worst,
                        100.0 * bound
                    ),
                ));
            }
        }
        let mut open = Open {
            next_id: id,
            ..Default::default()
        };
        if let Some(cfg) = &scene.inflow {
            let st = InflowState::new(cfg, dx);
            let surface = cfg.bed_z + st.rows as f64 * dx;
            st.fill(&mut p, &mut open.next_id, mass, |z| {
                eos.density(ph.rho0 * ph.g * (surface - z))
            });
            if cfg.bed_z + cfg.depth > domain[1][1] {
                return Err(crate::error::scene_err(
                    "inflow.depth",
                    "reaches above the domain",
                ));
            }
            open.inflow = Some(st);
        }
        open.created = p.kind.iter().filter(|k| k.moves()).count() as u64;
        if let Some(w) = &scene.weir {
            open.lines.push(Line {
                name: "weir".into(),
                x: w.crest_x,
                z: [w.gauge_foot(&scene.wall), f64::INFINITY],
            });
            open.window = w.discharge_window;
        } else {
            open.window = 0.25;
        }
        for l in &scene.discharge_line {
            open.lines.push(Line {
                name: l.name.clone(),
                x: l.x,
                z: l.z,
            });
        }
        open.line_vol = vec![0.0; open.lines.len()];
        for i in 0..p.len() {
            if p.kind[i] == Kind::Fluid
                && !(p.x[i] >= domain[0][0]
                    && p.x[i] <= domain[0][1]
                    && p.z[i] >= domain[1][0]
                    && p.z[i] <= domain[1][1])
            {
                return Err(crate::error::scene_err(
                    "domain",
                    format!(
                        "fluid at ({:.4}, {:.4}) lies outside the domain",
                        p.x[i], p.z[i]
                    ),
                ));
            }
        }
        let skin = SKIN * dx;
        let cell = support + skin;
        let grid = CellGrid::new(
            [domain[0][0] - cell, domain[0][1] + cell],
            [domain[1][0] - cell, domain[1][1] + cell],
            cell,
        );
        let threads = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1);
        let n = p.len();
        let mut sim = Simulation {
            scene,
            dx,
            eos,
            prm,
            p,
            grid,
            nbrs: NeighbourList::default(),
            skin,
            domain,
            pres: vec![0.0; n],
            vol: vec![0.0; n],
            packed: vec![Packed::default(); n],
            extrapolated: vec![Derived::default(); n],
            partial: vec![Partial::default(); n],
            left: vec![[0.0; 4]; n],
            column_bufs: Vec::new(),
            y0: Default::default(),
            acc: Default::default(),
            order: Vec::new(),
            cell_velocities: Vec::new(),
            scratch_cells: Vec::new(),
            scratch: Vec::new(),
            time: 0.0,
            steps: 0,
            last: StepInfo::default(),
            total_pairs: 0,
            threads,
            pool: std::sync::Arc::new(build_pool(threads)?),
            wall_normal,
            open,
            stale: false,
            built: Default::default(),
            list_reuses: 0,
            fuse_first_stage: true,
            vector_rates: true,
            list_refreshes: 0,
            phases: PhaseTimes::default(),
            reuse_boxes: Vec::new(),
            reuse_ring: Vec::new(),
            mendable: true,
            reuse_tmp: Vec::new(),
            refresh_boxes: Default::default(),
        };
        sim.record_history();
        sim.sort(None)?;
        sim.derive();
        Ok(sim)
    }
}
