//! Tick placement and tick-label formatting for linear and log axes.

/// Computes "nice" tick values (1, 2 or 5 times a power of ten apart)
/// inside `[lo, hi]`, at most `max_ticks` of them (minimum 2 is assumed).
/// Returns an empty vector for non-finite input and `[lo]` if `lo == hi`.
pub fn nice_ticks(lo: f64, hi: f64, max_ticks: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || max_ticks == 0 {
        return Vec::new();
    }
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    let span = hi - lo;
    if span == 0.0 || !span.is_finite() {
        return vec![lo];
    }
    let max = max_ticks.max(2) as f64;
    let mut k = (span / max).log10().floor() as i32 - 1;
    loop {
        for m in [1i64, 2, 5] {
            let step = m as f64 * 10f64.powi(k);
            if lo.abs().max(hi.abs()) / step > 1e15 {
                continue;
            }
            let i0 = (lo / step - 1e-9).ceil() as i64;
            let i1 = (hi / step + 1e-9).floor() as i64;
            if (i1 - i0 + 1) as f64 <= max {
                let val = |i: i64| {
                    let n = (i * m) as f64;
                    if k >= 0 {
                        n * 10f64.powi(k)
                    } else {
                        n / 10f64.powi(-k)
                    }
                };
                return (i0..=i1).map(val).collect();
            }
        }
        k += 1;
    }
}

/// Exact-as-possible `m * 10^k` (parsed from text, so `1e-4` is the same
/// double as the literal).
pub(super) fn pow10m(m: u32, k: i32) -> f64 {
    format!("{m}e{k}").parse().unwrap_or(f64::NAN)
}

/// Computes ticks for a log axis on `[lo, hi]` (both must be positive):
/// whole decades (every n-th decade if there are more than `max_ticks`),
/// 1-2-5 multiples for ranges of about two decades or less, and linear nice
/// ticks for very narrow ranges.
pub fn log_ticks(lo: f64, hi: f64, max_ticks: usize) -> Vec<f64> {
    if !(lo > 0.0 && hi > 0.0 && lo.is_finite() && hi.is_finite()) || max_ticks == 0 {
        return Vec::new();
    }
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    let max = max_ticks.max(2);
    let kmin = (lo.log10() - 1e-9).ceil() as i32;
    let kmax = (hi.log10() + 1e-9).floor() as i32;
    let ndec = kmax - kmin + 1;
    if ndec <= 2 {
        let inside = |v: &f64| *v >= lo * (1.0 - 1e-9) && *v <= hi * (1.0 + 1e-9);
        let mut v: Vec<f64> = (kmin - 1..=kmax)
            .flat_map(|k| [1, 2, 5].map(|m| pow10m(m, k)))
            .filter(inside)
            .collect();
        if v.len() > max {
            v.retain(|t| (t.log10() - t.log10().round()).abs() < 1e-9);
        }
        if v.len() >= 2 {
            return v;
        }
        return nice_ticks(lo, hi, max)
            .into_iter()
            .filter(|t| *t > 0.0)
            .collect();
    }
    let mut step = 1;
    while (ndec - 1) / step + 1 > max as i32 {
        step += 1;
    }
    let mut first = kmin.div_euclid(step) * step;
    if first < kmin {
        first += step;
    }
    if (kmax - first) / step < 1 {
        first = kmin;
    }
    (first..=kmax)
        .step_by(step as usize)
        .map(|k| pow10m(1, k))
        .collect()
}

/// Formats tick values compactly. Linear axes use a common number of
/// decimals derived from the tick spacing (`0.25` -> `0.25`, `250`), or
/// scientific notation (`2.5e6`, `1e-4`) for very large or small values.
/// Log axes print `0.001`..`10000` plainly and other values as `1e-4`.
/// Zero is always `"0"`.
pub fn format_ticks(ticks: &[f64], log: bool) -> Vec<String> {
    let sci = |v: f64, digits: usize| {
        let s = format!("{:.*e}", digits, v);
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        format!("{m}e{e}")
    };
    let exp10 = |v: f64| (v.abs().log10() + 1e-9).floor() as i32;
    if log {
        return ticks
            .iter()
            .map(|&v| match exp10(v) {
                e if (-3..=4).contains(&e) => format!("{}", v),
                _ => sci(v, 2),
            })
            .collect();
    }
    let step = match ticks {
        [a, b, ..] => (b - a).abs(),
        [a] if *a != 0.0 => a.abs(),
        _ => 1.0,
    };
    let maxabs = ticks.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let use_sci = !(1e-3..1e5).contains(&maxabs);
    let sexp = exp10(step);
    ticks
        .iter()
        .map(|&v| {
            if v == 0.0 || !v.is_finite() {
                return if v == 0.0 { "0".into() } else { format!("{v}") };
            }
            if use_sci {
                sci(v, (exp10(v) - sexp).clamp(0, 15) as usize)
            } else {
                let s = format!("{:.*}", (-sexp).clamp(0, 15) as usize, v);
                let neg_zero = s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.');
                if neg_zero {
                    s[1..].to_string()
                } else {
                    s
                }
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_tick_values() {
        assert_eq!(nice_ticks(0.0, 1.0, 6), vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(
            nice_ticks(0.0, 10.0, 11),
            (0..=10).map(f64::from).collect::<Vec<_>>()
        );
        assert_eq!(
            nice_ticks(-3.7, 12.2, 8),
            vec![-2.0, 0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0]
        );
        assert_eq!(nice_ticks(0.0012, 0.0047, 5), vec![0.002, 0.003, 0.004]);
        assert_eq!(nice_ticks(3.0, 3.0, 5), vec![3.0]);
        assert!(nice_ticks(f64::NAN, 1.0, 5).is_empty());
    }

    #[test]
    fn log_tick_values() {
        assert_eq!(log_ticks(1e-4, 1e-1, 8), vec![1e-4, 1e-3, 1e-2, 1e-1]);
        assert_eq!(log_ticks(0.9e-4, 1.2e-1, 8), vec![1e-4, 1e-3, 1e-2, 1e-1]);
        assert_eq!(log_ticks(1.0, 1e12, 5), vec![1.0, 1e3, 1e6, 1e9, 1e12]);
        assert_eq!(
            log_ticks(0.5, 20.0, 8),
            vec![0.5, 1.0, 2.0, 5.0, 10.0, 20.0]
        );
        assert_eq!(log_ticks(2.1, 2.9, 5), vec![2.2, 2.4, 2.6, 2.8]);
        assert!(log_ticks(-1.0, 10.0, 5).is_empty());
    }

    #[test]
    fn tick_labels() {
        let f = |t: &[f64], log| format_ticks(t, log);
        assert_eq!(
            f(&[1e-4, 1e-3, 1e-2, 1e-1], true),
            ["1e-4", "0.001", "0.01", "0.1"]
        );
        assert_eq!(f(&[1.0, 1e3, 1e6], true), ["1", "1000", "1e6"]);
        assert_eq!(f(&[0.0, 50.0, 250.0], false), ["0", "50", "250"]);
        assert_eq!(
            f(&[-0.5, 0.0, 0.5, 1.0], false),
            ["-0.5", "0", "0.5", "1.0"]
        );
        assert_eq!(f(&[0.001, 0.002], false), ["0.001", "0.002"]);
        assert_eq!(f(&[0.0, 2e-4, 4e-4], false), ["0", "2e-4", "4e-4"]);
        assert_eq!(f(&[2e6, 2.5e6], false), ["2e6", "2.5e6"]);
    }
}
