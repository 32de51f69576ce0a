//! `[resolution] h_over_dx = "auto"`: the coarsest measured H/Δx that meets
//! an accuracy target (`target_cd_error`, the discharge coefficient's
//! relative error against (12)), from a table of measured case-D runs.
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

/// [`pick_from`] on the measured case-D table [`CASE_D`].
pub fn pick(target: f64) -> Result<Choice> {
    pick_from(&CASE_D, target)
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
        // 20 (3.56 %) misses 0.035 although 10 and 15 meet it.
        assert_eq!(pick(0.035).unwrap().h_over_dx, 30.0);
        // 40 (3.04 %) misses 0.03 by a hair, so 30 does not count either.
        assert_eq!(pick(0.03).unwrap().h_over_dx, 80.0);
        assert_eq!(pick(0.0305).unwrap().h_over_dx, 30.0);
        assert_eq!(pick(0.025).unwrap().h_over_dx, 80.0);
        assert_eq!(pick(0.036).unwrap().h_over_dx, 10.0);
        let c = pick(0.5).unwrap();
        assert_eq!((c.h_over_dx, c.cd_error, c.wall_s), (10.0, 0.02673, 0.53));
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
                assert!(reason.contains("2.21 % from H/Δx = 80 on"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(pick(-1.0), Err(Error::Scene { .. })));
        assert!(matches!(pick(f64::NAN), Err(Error::Scene { .. })));
        assert!(pick_from(&[], 0.5).is_err());
    }

    #[test]
    fn the_table_is_ordered_coarsest_first_with_cost_rising() {
        for w in CASE_D.windows(2) {
            assert!(w[0].h_over_dx < w[1].h_over_dx);
            assert!(w[0].wall_s < w[1].wall_s);
        }
        // The upper nappe converges (15 and 20 are within 0.002 h0 of each
        // other; the finest entry is the most accurate).
        let last = CASE_D[CASE_D.len() - 1].upper_nappe_error;
        assert!(CASE_D[..CASE_D.len() - 1]
            .iter()
            .all(|m| m.upper_nappe_error > last));
    }
}
