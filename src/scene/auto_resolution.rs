//! `[resolution] h_over_dx = "auto"`: the coarsest measured H/Δx that meets
//! an accuracy target (`target_cd_error`, the discharge coefficient's
//! relative error against (12)) at the scene's head, from the weir's
//! measured rating curve ([`RATING`], `weirsph sweep heads`).
//!
//! The field `resolution.h_over_dx` is a [`HOverDx`]: a number, as before,
//! or the string `"auto"`.

use crate::error::{scene_err, Result};
use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// One measured resolution of case D (the weir with steady inflow, 3.01 s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Measured {
    /// H/Δx.
    pub h_over_dx: f64,
    /// |Cd error| against (12) (relative).
    pub cd_error: f64,
    /// Mean upper-nappe distance to Lodomez (15), in h0.
    pub upper_nappe_error: f64,
    /// Wall seconds of the full run (2 threads, loaded 2-core machine).
    pub wall_s: f64,
}

/// Measured case-D accuracy by resolution, coarsest first: `weirsph sweep
/// weir --ladder 10,15,20,30,40` (its `sweep.csv`: `error2` is |Cd error|,
/// `error` the upper-nappe error, `wall_s`) and `weirsph validate weir
/// --h-over-dx 80`, run on 2026-12-15 with the landed code (mixed-precision
/// pair loop) on the paper's domain (CFL 1.2), 2 threads. The Cd error is
/// not monotone in H/Δx (2.7 % at 10, 3.6 % at 20, 3.0 % at 40): coarse runs
/// can meet a target by luck, which is why [`pick_from`] asks every finer
/// entry to meet it too.
pub const CASE_D: [Measured; 6] = [
    Measured {
        h_over_dx: 10.0,
        cd_error: 0.02673,
        upper_nappe_error: 0.1160,
        wall_s: 0.53,
    },
    Measured {
        h_over_dx: 15.0,
        cd_error: 0.02581,
        upper_nappe_error: 0.0519,
        wall_s: 1.63,
    },
    Measured {
        h_over_dx: 20.0,
        cd_error: 0.03555,
        upper_nappe_error: 0.0538,
        wall_s: 3.43,
    },
    Measured {
        h_over_dx: 30.0,
        cd_error: 0.02116,
        upper_nappe_error: 0.0313,
        wall_s: 15.3,
    },
    Measured {
        h_over_dx: 40.0,
        cd_error: 0.03036,
        upper_nappe_error: 0.0262,
        wall_s: 26.7,
    },
    Measured {
        h_over_dx: 80.0,
        cd_error: 0.02206,
        upper_nappe_error: 0.0202,
        wall_s: 182.5,
    },
];

/// The heads h/w of the rating-curve study (`weirsph sweep heads`).
pub const RATING_HEADS: [f64; 6] = [0.1, 0.2, 0.33, 0.5, 0.73, 1.0];

/// One resolution of the rating curve: |Cd error| against (12) and the wall
/// seconds of each point (1 thread), at [`RATING_HEADS`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RatingRow {
    /// H/Δx (H = w + h, the upstream depth).
    pub h_over_dx: f64,
    /// |Cd error| at each head.
    pub cd_error: [f64; 6],
    /// Wall seconds of each point's run to settled (1 thread).
    pub wall_s: [f64; 6],
}

/// The rating curve measured by `weirsph sweep heads --ladder 10,20,40
/// --threads 1` on 2026-12-15 with the landed code (normal-directed wall
/// repulsion, the gauge from the plate's foot): each point run until
/// settled or 20 s (`docs/VALIDATION.md`, "Operating envelope"). At H/Δx 10 the heads below h/w 0.5 are under 4 Δx and
/// far off; the low heads converge slowly (h/w 0.1 at 40: +19 %).
pub const RATING: [RatingRow; 3] = [
    RatingRow {
        h_over_dx: 10.0,
        cd_error: [0.4293, 0.6059, 0.1877, 0.0736, 0.0186, 0.0447],
        wall_s: [7.2, 6.4, 6.0, 1.2, 1.6, 1.7],
    },
    RatingRow {
        h_over_dx: 20.0,
        cd_error: [0.5211, 0.0770, 0.0085, 0.0205, 0.0158, 0.0112],
        wall_s: [50.8, 17.5, 18.7, 10.8, 8.9, 10.0],
    },
    RatingRow {
        h_over_dx: 40.0,
        cd_error: [0.0996, 0.0185, 0.0022, 0.0119, 0.0135, 0.0126],
        wall_s: [392.5, 85.1, 146.1, 86.3, 63.2, 74.0],
    },
];

/// The table of [`pick_from`] at head `h_over_w`: per resolution the worse
/// of the two measured heads around it (the nearest one outside the
/// measured range), so that a point between two measured ones is not
/// credited with the better of them.
pub fn table_at(h_over_w: f64) -> Vec<Measured> {
    let hs = RATING_HEADS;
    // A head within 0.01 of a measured one is taken as that one (the
    // default scene's 0.22/0.3 = 0.733 as 0.73).
    let (a, b) = match hs.iter().position(|&h| (h - h_over_w).abs() <= 0.01) {
        Some(k) => (k, k),
        None => {
            let k = hs
                .iter()
                .position(|&h| h > h_over_w)
                .unwrap_or(hs.len() - 1);
            if k == 0 || h_over_w > hs[hs.len() - 1] {
                (k, k)
            } else {
                (k - 1, k)
            }
        }
    };
    RATING
        .iter()
        .map(|r| {
            let nappe = CASE_D
                .iter()
                .find(|m| m.h_over_dx == r.h_over_dx)
                .map_or(0.0, |m| m.upper_nappe_error);
            Measured {
                h_over_dx: r.h_over_dx,
                cd_error: r.cd_error[a].max(r.cd_error[b]),
                upper_nappe_error: nappe,
                wall_s: r.wall_s[a].max(r.wall_s[b]),
            }
        })
        .collect()
}

/// The resolution picked for a target (reported in `summary.json` as `auto_resolution`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Choice {
    /// The requested |Cd error|.
    pub target_cd_error: f64,
    /// The chosen H/Δx.
    pub h_over_dx: f64,
    /// The table's |Cd error| at that H/Δx.
    pub cd_error: f64,
    /// The table's upper-nappe error (h0) at that H/Δx.
    pub upper_nappe_error: f64,
    /// The table's wall seconds at that H/Δx.
    pub wall_s: f64,
}

/// The coarsest entry of `table` from which on every finer entry meets
/// `target` too (a coarse run that meets it by luck, with a finer one that
/// does not, is not chosen); a scene error on `resolution.target_cd_error`
/// naming the best available if none does.
pub fn pick_from(table: &[Measured], target: f64) -> Result<Choice> {
    const FIELD: &str = "resolution.target_cd_error";
    if !(target.is_finite() && target > 0.0) {
        return Err(scene_err(
            FIELD,
            format!("must be a positive finite number, got {target}"),
        ));
    }
    let mut sorted: Vec<Measured> = table.to_vec();
    sorted.sort_by(|a, b| a.h_over_dx.total_cmp(&b.h_over_dx));
    let meets = |m: &Measured| m.cd_error <= target * (1.0 + 1e-12);
    let first = (0..sorted.len()).find(|&k| sorted[k..].iter().all(meets));
    if let Some(m) = first.map(|k| sorted[k]) {
        return Ok(Choice {
            target_cd_error: target,
            h_over_dx: m.h_over_dx,
            cd_error: m.cd_error,
            upper_nappe_error: m.upper_nappe_error,
            wall_s: m.wall_s,
        });
    }
    // The smallest target that can be met: the lowest worst error over the
    // entries from some resolution on.
    let best = (0..sorted.len())
        .map(|k| {
            let worst = sorted[k..].iter().map(|m| m.cd_error).fold(0.0, f64::max);
            (worst, sorted[k].h_over_dx)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    Err(scene_err(
        FIELD,
        match best {
            Some((err, n)) => format!(
                "no measured resolution meets |Cd error| ≤ {:.2} %; the best available is {:.2} % from H/Δx = {} on",
                100.0 * target,
                100.0 * err,
                n
            ),
            None => "no measured resolutions to choose from".to_string(),
        },
    ))
}

/// [`pick_from`] on the rating curve at head `h_over_w` ([`table_at`]).
pub fn pick_for(target: f64, h_over_w: f64) -> Result<Choice> {
    if !(h_over_w.is_finite() && h_over_w > 0.0) {
        return Err(scene_err(
            "weir.design_head",
            format!("\"auto\" needs a positive head over the weir height, got h/w = {h_over_w}"),
        ));
    }
    pick_from(&table_at(h_over_w), target)
}

/// [`pick_for`] at the default scene's head, h/w = 0.22/0.3.
pub fn pick(target: f64) -> Result<Choice> {
    pick_for(target, 0.22 / 0.3)
}

/// `resolution.h_over_dx`: a number or `"auto"`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HOverDx {
    /// H/Δx given directly.
    Value(f64),
    /// Chosen by [`pick`] from `resolution.target_cd_error`.
    Auto,
}

impl Serialize for HOverDx {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            HOverDx::Value(n) => s.serialize_f64(*n),
            HOverDx::Auto => s.serialize_str("auto"),
        }
    }
}

struct HOverDxVisitor;

impl Visitor<'_> for HOverDxVisitor {
    type Value = HOverDx;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a number (H/Δx) or \"auto\"")
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<HOverDx, E> {
        Ok(HOverDx::Value(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<HOverDx, E> {
        Ok(HOverDx::Value(v as f64))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<HOverDx, E> {
        Ok(HOverDx::Value(v as f64))
    }

    fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<HOverDx, E> {
        if v == "auto" {
            Ok(HOverDx::Auto)
        } else {
            Err(E::invalid_value(de::Unexpected::Str(v), &self))
        }
    }
}

impl<'de> Deserialize<'de> for HOverDx {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<HOverDx, D::Error> {
        d.deserialize_any(HOverDxVisitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;

    #[test]
    fn picks_the_coarsest_entry_that_meets_the_target() {
        // At the default scene's head (h/w 0.733, taken as 0.73): 10 → 1.86 %,
        // 20 → 1.58 %, 40 → 1.35 %.
        assert_eq!(pick(0.035).unwrap().h_over_dx, 10.0);
        // The old case-D table flipped between 80 and 30 here (0.03 and
        // 0.0305): the rating curve's neighbours agree.
        assert_eq!(pick(0.03).unwrap().h_over_dx, 10.0);
        assert_eq!(pick(0.0305).unwrap().h_over_dx, 10.0);
        assert_eq!(pick(0.018).unwrap().h_over_dx, 20.0);
        assert_eq!(pick(0.015).unwrap().h_over_dx, 40.0);
        let c = pick(0.5).unwrap();
        assert_eq!((c.h_over_dx, c.cd_error, c.wall_s), (10.0, 0.0186, 1.6));
        // Between measured heads the worse neighbour counts: at h/w 0.6
        // H/Δx 10 carries 0.5's 7.4 %, 40 carries 0.73's 1.35 %.
        let t = table_at(0.6);
        assert_eq!(
            (t[0].cd_error, t[1].cd_error, t[2].cd_error),
            (0.0736, 0.0205, 0.0135)
        );
        // Small heads need fine resolution: h/w 0.2 within 3 % only at 40.
        assert_eq!(pick_for(0.03, 0.2).unwrap().h_over_dx, 40.0);
        assert!(pick_for(0.03, 0.1).is_err());
        assert!(pick_for(0.03, 0.0).is_err() && pick_for(0.03, f64::NAN).is_err());
        // A coarse entry that meets the target by luck, with a finer one
        // that does not, is passed over.
        let m = |n: f64, e: f64| Measured {
            h_over_dx: n,
            cd_error: e,
            upper_nappe_error: 0.0,
            wall_s: 0.0,
        };
        let lucky = [m(10.0, 0.01), m(20.0, 0.04), m(40.0, 0.015)];
        assert_eq!(pick_from(&lucky, 0.02).unwrap().h_over_dx, 40.0);
    }

    #[test]
    fn an_unreachable_target_names_the_field_and_the_best_available() {
        match pick(0.001) {
            Err(Error::Scene { field, reason }) => {
                assert_eq!(field, "resolution.target_cd_error");
                assert!(reason.contains("1.35 % from H/Δx = 40 on"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(pick(-1.0), Err(Error::Scene { .. })));
        assert!(matches!(pick(f64::NAN), Err(Error::Scene { .. })));
        assert!(pick_from(&[], 0.5).is_err());
    }

    #[test]
    fn the_tables_are_ordered_coarsest_first() {
        for w in CASE_D.windows(2) {
            assert!(w[0].h_over_dx < w[1].h_over_dx);
            assert!(w[0].wall_s < w[1].wall_s);
        }
        for w in RATING.windows(2) {
            assert!(w[0].h_over_dx < w[1].h_over_dx);
        }
        // The rating curve converges at the heads that are resolved: from
        // h/w 0.2 on, 40 is within 2 % everywhere; 10 is not below 0.5.
        assert!(RATING[2].cd_error[1..].iter().all(|&e| e < 0.02));
        assert!(RATING[0].cd_error[..3].iter().all(|&e| e > 0.15));
    }
}
