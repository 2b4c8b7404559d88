//! Alternated GPU timing, the one loop the tools time with: items are drawn round after round,
//! each once per round in a fixed order, so a slow spell of the machine hits every item alike,
//! and a first round warms every pipeline up without being kept.

use anyhow::Result;

/// The frame times of `items` items: one warm-up round (not kept), then `rounds` rounds, each
/// calling `time(k)` for every item `k` in order (it draws item `k` once and returns its
/// milliseconds). One `Vec` of `rounds` times per item.
///
/// # Errors
/// The first error of `time`.
pub fn alternated(
    items: usize,
    rounds: u32,
    mut time: impl FnMut(usize) -> Result<f64>,
) -> Result<Vec<Vec<f64>>> {
    let mut ms = vec![Vec::with_capacity(rounds as usize); items];
    for round in 0..=rounds {
        for (k, times) in ms.iter_mut().enumerate() {
            let t = time(k)?;
            if round > 0 {
                times.push(t);
            }
        }
    }
    Ok(ms)
}

/// The median of each item's times of [`alternated`].
///
/// # Errors
/// As [`alternated`].
pub fn alternated_medians(
    items: usize,
    rounds: u32,
    time: impl FnMut(usize) -> Result<f64>,
) -> Result<Vec<f64>> {
    Ok(alternated(items, rounds, time)?
        .iter()
        .map(|v| median(v))
        .collect())
}

/// The median (the mean of the middle two for an even count; NaN for none).
#[must_use]
pub fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounds_alternate_and_the_warm_up_is_dropped() {
        let mut order = Vec::new();
        let ms = alternated(2, 3, |k| {
            order.push(k);
            Ok(order.len() as f64)
        })
        .unwrap();
        assert_eq!(order, [0, 1, 0, 1, 0, 1, 0, 1]);
        assert_eq!(ms, vec![vec![3.0, 5.0, 7.0], vec![4.0, 6.0, 8.0]]);
        assert_eq!(median(&[3.0, 1.0, 2.0, 10.0]), 2.5);
        assert!(median(&[]).is_nan());
    }
}
