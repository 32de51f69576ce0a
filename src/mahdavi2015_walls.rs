//! Multi-layer dummy-particle walls (Mahdavi & Talebbeydokhti 2015).
//!
//! A wall is a union of solid rectangles. Dummy particles sit on a square
//! lattice of spacing Δx anchored at each rectangle's `anchor` (a point of its
//! fluid-facing corner), shifted by `wall_offset`·Δx into the solid; only the
//! `wall_layers` nodes nearest a face are kept (a node is kept when a point
//! k·Δx away, k ≤ layers, in one of the 8 lattice directions, lies outside
//! every solid). Nodes of the *first* layer (a point one step away is
//! outside) also exert the soft repulsion of [`repulsion`]. A node within
//! Δx/2 of an earlier one is dropped, so overlapping rectangles do not double
//! particles.
//!
//! Dummy state (the paper is silent; this is the standard choice of
//! METHOD.md §3): velocity zero; pressure extrapolated from the fluid
//! neighbours with the hydrostatic term, `p_w = Σ_f (p_f + ρ_f g (z_f − z_w)) W V_f / Σ_f W V_f`
//! (zero without fluid neighbours); density from the inverse EOS; mass `weight · ρ0 Δx²` (see [`WallNode::weight`]).

use crate::real::Real;

use crate::scene::WallBlock;

const TOL: f64 = 1e-9;

/// Height of the block's top at x: `z[1]`, or under a 45° bevel from the
/// upstream top corner, `z[1] − (x − x[0])`.
#[inline]
fn top_at(w: &WallBlock, x: f64) -> f64 {
    if w.bevel {
        w.z[1] - (x - w.x[0]).max(0.0)
    } else {
        w.z[1]
    }
}

/// Whether (x, z) lies inside (or on the boundary of) any rectangle.
pub fn inside_any(walls: &[WallBlock], x: f64, z: f64, grow: f64) -> bool {
    walls.iter().any(|w| {
        let top = top_at(w, x);
        x >= w.x[0] - grow - TOL
            && x <= w.x[1] + grow + TOL
            && z >= w.z[0] - grow - TOL
            && z <= top + grow + TOL
    })
}

/// Whether (x, z) lies strictly inside any rectangle, by more than `margin`
/// from every face. Under a bevel the distance is the normal one,
/// (top − z)/√2: on the 45° staircase two rows of nodes (at normal depths 0
/// and Δx/√2) are first-layer nodes, and a vertical measure would flag a
/// particle that is still among them.
pub fn strictly_inside_any(walls: &[WallBlock], x: f64, z: f64, margin: f64) -> bool {
    walls.iter().any(|w| {
        let below_top = if w.bevel {
            (top_at(w, x) - z) * std::f64::consts::FRAC_1_SQRT_2
        } else {
            w.z[1] - z
        };
        x > w.x[0] + margin && x < w.x[1] - margin && z > w.z[0] + margin && below_top > margin
    })
}

/// A generated dummy node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallNode {
    /// x (m).
    pub x: f64,
    /// z (m).
    pub z: f64,
    /// Whether it belongs to the first (repulsive) layer.
    pub first: bool,
    /// Fraction of the node's Δx × Δx cell inside the solid (1 in the bulk,
    /// ½ on a face, ¾ or ¼ at corners): its mass is `weight · ρ0 Δx²`, so
    /// fluid cells and dummy cells tile the plane without overlap.
    pub weight: f64,
    /// Outward unit normal of a first-layer node, the direction of its
    /// repulsion (zero for the inner layers).
    pub normal: [f64; 2],
}

/// Fraction of the cell of side `dx` centred at (x, z) inside the solids (4 × 4 samples).
fn cell_fraction(walls: &[WallBlock], x: f64, z: f64, dx: f64) -> f64 {
    let mut inside = 0;
    for a in 0..4 {
        for b in 0..4 {
            let sx = x + (a as f64 - 1.5) * 0.25 * dx;
            let sz = z + (b as f64 - 1.5) * 0.25 * dx;
            if inside_any(walls, sx, sz, 0.0) {
                inside += 1;
            }
        }
    }
    inside as f64 / 16.0
}

const DIRS: [(f64, f64); 8] = [
    (1.0, 0.0),
    (-1.0, 0.0),
    (0.0, 1.0),
    (0.0, -1.0),
    (1.0, 1.0),
    (1.0, -1.0),
    (-1.0, 1.0),
    (-1.0, -1.0),
];

/// Generates the dummy nodes of all wall rectangles, in a deterministic order.
pub fn generate(walls: &[WallBlock], dx: f64, layers: usize, offset: f64) -> Vec<WallNode> {
    let outside = |x: f64, z: f64| !inside_any(walls, x, z, 0.0);
    let mut nodes: Vec<WallNode> = Vec::new();
    let mut seen: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
    let key = |x: f64, z: f64| ((x / dx).floor() as i64, (z / dx).floor() as i64);
    let reach = layers as f64 * dx;
    for w in walls {
        let a = w.anchor.unwrap_or([0.0, 0.0]);
        // Lattice x = a0 + (i + s_x·offset)·dx, where s_x shifts into the solid
        // from the anchor's side: for an anchor on the left face (a0 ≈ x0) the
        // solid is to the right of it.
        let sx = if (a[0] - w.x[0]).abs() <= (a[0] - w.x[1]).abs() {
            1.0
        } else {
            -1.0
        };
        let sz = if (a[1] - w.z[0]).abs() <= (a[1] - w.z[1]).abs() {
            1.0
        } else {
            -1.0
        };
        // Only the part of the rectangle within `reach` of the outside matters;
        // clip the scan to the rectangle expanded... limited to a band.
        let xlo = w.x[0];
        let xhi = w.x[1];
        let zlo = w.z[0];
        let zhi = w.z[1];
        let i0 = ((xlo - a[0]) / dx - sx * offset).floor() as i64 - 1;
        let i1 = ((xhi - a[0]) / dx - sx * offset).ceil() as i64 + 1;
        let j0 = ((zlo - a[1]) / dx - sz * offset).floor() as i64 - 1;
        let j1 = ((zhi - a[1]) / dx - sz * offset).ceil() as i64 + 1;
        for j in j0..=j1 {
            let z = a[1] + (j as f64 + sz * offset) * dx;
            if z < zlo - TOL || z > zhi + TOL {
                continue;
            }
            // Skip rows deep inside the solid quickly.
            for i in i0..=i1 {
                let x = a[0] + (i as f64 + sx * offset) * dx;
                if x < xlo - TOL || x > xhi + TOL {
                    continue;
                }
                // Above a bevel the rectangle is not solid.
                if !inside_any(std::slice::from_ref(w), x, z, 0.0) {
                    continue;
                }
                let top = top_at(w, x);
                if x - xlo > reach + dx
                    && xhi - x > reach + dx
                    && z - zlo > reach + dx
                    && top - z > reach + dx
                {
                    // Far from this rectangle's own faces: it can still be near a
                    // face of the union only if near another rectangle's edge,
                    // which the generic test below would catch; but a node deep
                    // inside its own rectangle is deep inside the union.
                    continue;
                }
                let mut depth = None;
                'k: for k in 1..=layers {
                    for (ux, uz) in DIRS {
                        if outside(x + ux * k as f64 * dx, z + uz * k as f64 * dx) {
                            depth = Some(k);
                            break 'k;
                        }
                    }
                }
                let Some(k) = depth else { continue };
                let kk = key(x, z);
                let mut dup = false;
                for di in -1..=1 {
                    for dj in -1..=1 {
                        if let Some(v) = seen.get(&(kk.0 + di, kk.1 + dj)) {
                            for &n in v {
                                let d2 = (nodes[n].x - x).powi(2) + (nodes[n].z - z).powi(2);
                                if d2 < 0.25 * dx * dx {
                                    dup = true;
                                }
                            }
                        }
                    }
                }
                if dup {
                    continue;
                }
                seen.entry(kk).or_default().push(nodes.len());
                nodes.push(WallNode {
                    x,
                    z,
                    first: k == 1,
                    weight: cell_fraction(walls, x, z, dx),
                    normal: if k == 1 {
                        outward_normal(&outside, x, z, dx)
                    } else {
                        [0.0, 0.0]
                    },
                });
            }
        }
    }
    nodes
}

/// Soft repulsion of a first-layer node on a fluid particle at squared
/// distance `r2`: the magnitude `a_max (1 − r/r0)²` for r < r0, zero beyond.
/// It acts along x_ij (radially from the node) while the particle is on
/// the fluid side of the node, x_ij · n ≥ 0, and along the node's outward
/// normal n ([`WallNode::normal`]) once it has got behind it: an impact into
/// a concave corner at coarse resolution put particles there, where the
/// radial push drove them deeper into the wall (h/w 0.1 at H/Δx 40 stopped
/// at 1.50 s). Along the normal everywhere was tried and dropped: at the
/// crest the nodes' normals point up and lifted the lower nappe (0.24 h0
/// from Lodomez at H/Δx 20, against 0.034 radially).
#[inline(always)]
pub fn repulsion(r2: f64, r0: f64, a_max: f64) -> f64 {
    if r2 >= r0 * r0 || r2 <= 0.0 {
        return 0.0;
    }
    repulsion_magnitude(r2.sqrt(), 1.0 / r0, a_max)
}

/// The magnitude `a_max (1 − r/r0)²` of [`repulsion`] inside its range
/// (the caller masks r ≥ r0), with `inv_r0` = 1/r0.
#[inline(always)]
pub fn repulsion_magnitude<R: Real>(r: R, inv_r0: R, a_max: R) -> R {
    let s = R::ONE - r * inv_r0;
    a_max * s * s
}

/// The acceleration of magnitude `mag` that a first-layer node with outward
/// normal `n` exerts on a fluid particle at x_ij = (`dx`, `dz`), |x_ij| =
/// `r` > 0 (see [`repulsion`]): along x_ij while x_ij · n ≥ 0, along n
/// once the particle is behind the node. Branch-free selects, so the lane
/// loop vectorises.
#[inline(always)]
pub fn repulsion_acceleration<R: Real>(mag: R, dx: R, dz: R, r: R, n: [R; 2]) -> [R; 2] {
    let fr = mag / r;
    let behind = dx * n[0] + dz * n[1] < R::ZERO;
    [
        if behind { mag * n[0] } else { fr * dx },
        if behind { mag * n[1] } else { fr * dz },
    ]
}

/// The outward normal of a first-layer node at (x, z): the normalised sum
/// of the lattice directions whose first step leaves the solid (on a face,
/// the face's normal; at a corner, the diagonal; under a 45° bevel, the
/// bevel's).
fn outward_normal(outside: &dyn Fn(f64, f64) -> bool, x: f64, z: f64, dx: f64) -> [f64; 2] {
    let (mut nx, mut nz) = (0.0, 0.0);
    for (ux, uz) in DIRS {
        if outside(x + ux * dx, z + uz * dx) {
            let l = (ux * ux + uz * uz).sqrt();
            nx += ux / l;
            nz += uz / l;
        }
    }
    let l = (nx * nx + nz * nz).sqrt();
    if l > 0.0 {
        [nx / l, nz / l]
    } else {
        [0.0, 0.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tank_walls() -> Vec<WallBlock> {
        let b = |x: [f64; 2], z: [f64; 2]| WallBlock {
            x,
            z,
            anchor: None,
            bevel: false,
        };
        vec![
            b([-1.0, 2.0], [-1.0, 0.0]),
            b([-1.0, 0.0], [-1.0, 0.75]),
            b([1.0, 2.0], [-1.0, 0.75]),
        ]
    }

    #[test]
    fn four_layers_on_the_bed_first_on_the_interface() {
        let dx = 0.05;
        let nodes = generate(&tank_walls(), dx, 4, 0.0);
        // Column at x = 0.5: bed nodes at z = 0, -dx, -2dx, -3dx only.
        let mut zs: Vec<f64> = nodes
            .iter()
            .filter(|n| (n.x - 0.5).abs() < 1e-9)
            .map(|n| n.z)
            .filter(|z| *z > -0.5)
            .collect();
        zs.sort_by(|a, b| b.partial_cmp(a).unwrap());
        assert_eq!(zs.len(), 4, "{zs:?}");
        for (k, z) in zs.iter().enumerate() {
            assert!((z + k as f64 * dx).abs() < 1e-9);
        }
        let first: Vec<_> = nodes
            .iter()
            .filter(|n| (n.x - 0.5).abs() < 1e-9 && n.first && n.z > -0.5)
            .collect();
        assert_eq!(first.len(), 1);
        assert!(first[0].z.abs() < 1e-9);
        // No duplicates anywhere.
        for (i, a) in nodes.iter().enumerate() {
            for b in &nodes[i + 1..] {
                assert!((a.x - b.x).powi(2) + (a.z - b.z).powi(2) > 0.2 * dx * dx);
            }
        }
    }

    #[test]
    fn offset_layers_sit_half_a_spacing_inside() {
        let dx = 0.05;
        let nodes = generate(&tank_walls(), dx, 4, 0.5);
        let mut zs: Vec<f64> = nodes
            .iter()
            .filter(|n| (n.x - 0.525).abs() < 1e-9)
            .map(|n| n.z)
            .filter(|z| *z > -0.5)
            .collect();
        zs.sort_by(|a, b| b.partial_cmp(a).unwrap());
        assert_eq!(zs.len(), 4, "{zs:?}");
        assert!((zs[0] + 0.5 * dx).abs() < 1e-9);
    }

    #[test]
    fn a_bevelled_plate_has_no_node_above_its_bevel() {
        // The weir plate of case D: upstream face x = 1.5, 0.12 m thick, top
        // at 0.3 m, the downstream top corner cut at 45°.
        let dx = 0.013;
        let plate = [WallBlock {
            x: [1.5, 1.62],
            z: [0.0, 0.3],
            anchor: Some([1.5, 0.3]),
            bevel: true,
        }];
        let nodes = generate(&plate, dx, 3, 0.5);
        for n in &nodes {
            assert!(
                n.z <= 0.3 - (n.x - 1.5) + 1e-9,
                "node above the bevel: {n:?}"
            );
        }
        // Every lattice column under the bevel carries a first-layer node
        // within Δx of the face, and three layers below it (no hole inside
        // the plate).
        for k in 0..9 {
            let x = 1.5 + (k as f64 + 0.5) * dx;
            let top = 0.3 - (x - 1.5);
            let column: Vec<_> = nodes
                .iter()
                .filter(|n| (n.x - x).abs() < 1e-9 && n.z > top - 4.0 * dx)
                .collect();
            assert!(
                column.iter().any(|n| n.first && top - n.z < dx),
                "no first-layer node under the bevel at x = {x}"
            );
            assert!(
                column.len() >= 3,
                "{} nodes under the bevel at x = {x}",
                column.len()
            );
        }
    }

    #[test]
    fn repulsion_is_compact_and_grows_toward_the_wall() {
        assert_eq!(repulsion(0.25, 0.5, 10.0), 0.0);
        let a = repulsion(0.1f64.powi(2), 0.5, 10.0);
        let b = repulsion(0.3f64.powi(2), 0.5, 10.0);
        assert!(a > b && b > 0.0);
        assert!((repulsion(1e-12, 0.5, 10.0) - 10.0).abs() < 1e-4);
    }

    #[test]
    fn first_layer_normals_point_out_of_the_solid() {
        // A bed with a plate standing on it (a concave corner at (1, 0))
        // and a bevelled crest.
        let walls = vec![
            WallBlock {
                x: [-1.0, 3.0],
                z: [-1.0, 0.0],
                anchor: None,
                bevel: false,
            },
            WallBlock {
                x: [1.0, 1.2],
                z: [0.0, 0.5],
                anchor: Some([1.0, 0.5]),
                bevel: true,
            },
        ];
        let dx = 0.05;
        let nodes = generate(&walls, dx, 3, 0.5);
        let first: Vec<&WallNode> = nodes.iter().filter(|n| n.first).collect();
        assert!(first.len() > 50);
        for n in &first {
            let l = (n.normal[0].powi(2) + n.normal[1].powi(2)).sqrt();
            assert!((l - 1.0).abs() < 1e-12, "{n:?}");
            // One step along the normal leaves the solid.
            assert!(
                !inside_any(&walls, n.x + n.normal[0] * dx, n.z + n.normal[1] * dx, 0.0),
                "{n:?}"
            );
        }
        let near = |x: f64, z: f64| {
            first
                .iter()
                .min_by(|a, b| {
                    let da = (a.x - x).powi(2) + (a.z - z).powi(2);
                    let db = (b.x - x).powi(2) + (b.z - z).powi(2);
                    da.partial_cmp(&db).unwrap()
                })
                .unwrap()
                .normal
        };
        let bed = near(0.5, 0.0);
        assert!(bed[0].abs() < 1e-12 && bed[1] == 1.0, "{bed:?}");
        let upstream_face = near(1.0, 0.25);
        assert!(upstream_face[0] == -1.0 && upstream_face[1].abs() < 1e-12);
        let downstream_face = near(1.2, 0.1);
        assert!(downstream_face[0] == 1.0, "{downstream_face:?}");
        // The concave foot of the downstream face: out along the diagonal.
        let foot = near(1.2 - 0.5 * dx, -0.5 * dx);
        let d = std::f64::consts::FRAC_1_SQRT_2;
        assert!(
            (foot[0] - d).abs() < 1e-12 && (foot[1] - d).abs() < 1e-12,
            "{foot:?}"
        );
        // Its neighbours on the face and on the bed lean towards it.
        let above = near(1.2 - 0.5 * dx, 0.5 * dx);
        let beside = near(1.2 + 0.5 * dx, -0.5 * dx);
        assert!(above[0] > 0.9 && above[1] > 0.3, "{above:?}");
        assert!(beside[1] > 0.9 && beside[0] > 0.3, "{beside:?}");
        assert!(nodes
            .iter()
            .filter(|n| !n.first)
            .all(|n| n.normal == [0.0, 0.0]));
    }
}
