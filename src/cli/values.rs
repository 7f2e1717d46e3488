//! Parsers of the numeric flags, so that clap refuses a value that makes no sense (NaN, an
//! infinity, a negative count, a request for unbounded work) before any work starts: exit 2,
//! with the flag and the allowed range named (`invalid value 'nan' for '--duration <S>': ...`).
//! Flags that take these parsers also set `allow_negative_numbers`, so that `-0.5` reaches the
//! parser as a value instead of reading as an unknown option `-0`. The limits are listed in
//! `docs/limits.md`.

pub(super) use planning::{MAX_BUDGET, MAX_SEARCH_ITERATIONS};

/// The most worker threads `--jobs` starts. A fixed number rather than a multiple of the cores,
/// so that the same command is accepted on every machine; more threads than cores only add
/// switching, and beyond a thousand the threads' stacks alone reserve gigabytes.
pub(super) const MAX_JOBS: usize = 1024;

/// The most maps, trials, frames or pairs one command makes: a study of 10,000 maps already
/// runs for hours.
pub(super) const MAX_RUNS: usize = 10_000;

/// The longest time limit, timeout or duration a flag takes, seconds (a day). `sim-bridge`
/// runs for longer without `--duration`, until it is stopped.
pub(super) const MAX_SECONDS: f64 = 86_400.0;

/// The fastest rate `sim-bridge` publishes at, hertz (its physics steps are 10 ms).
pub(super) const MAX_RATE_HZ: f64 = 1000.0;

/// The coarsest ground sampling distance a flag takes, millimetres per pixel (a metre: no arm
/// camera sees rocks at that scale).
pub(super) const MAX_GSD_MM: f64 = 1000.0;

/// A whole number from `MIN` to `MAX`.
pub(super) fn count<const MIN: usize, const MAX: usize>(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if (MIN..=MAX).contains(&n) => Ok(n),
        _ => Err(format!("must be a whole number from {MIN} to {MAX}")),
    }
}

/// A sensing budget (or an action's cost): a whole number from 1 to [`MAX_BUDGET`].
pub(super) fn budget(text: &str) -> Result<u32, String> {
    match text.trim().parse::<u32>() {
        Ok(n) if (1..=MAX_BUDGET).contains(&n) => Ok(n),
        _ => Err(format!("must be a whole number from 1 to {MAX_BUDGET}")),
    }
}

/// A finite number in `(0, max]`; `what` says what it counts, for the error.
fn positive_up_to(text: &str, max: f64, what: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= max => Ok(v),
        _ => Err(format!(
            "must be a positive number of {what}, at most {max}"
        )),
    }
}

/// A time in seconds, positive and at most [`MAX_SECONDS`].
pub(super) fn seconds(text: &str) -> Result<f64, String> {
    positive_up_to(text, MAX_SECONDS, "seconds")
}

/// A rate in hertz, positive and at most [`MAX_RATE_HZ`].
pub(super) fn rate_hz(text: &str) -> Result<f64, String> {
    positive_up_to(text, MAX_RATE_HZ, "hertz")
}

/// A ground sampling distance in millimetres per pixel, positive and at most [`MAX_GSD_MM`].
pub(super) fn gsd_mm(text: &str) -> Result<f64, String> {
    positive_up_to(text, MAX_GSD_MM, "millimetres per pixel")
}

/// A probability strictly between 0 and 1.
pub(super) fn open_probability(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(p) if p > 0.0 && p < 1.0 => Ok(p),
        _ => Err("must be a probability strictly between 0 and 1".to_string()),
    }
}

/// A ROS domain id: 0 to 232, as every ROS 2 tool takes it.
pub(super) fn domain_id(text: &str) -> Result<u16, String> {
    match text.trim().parse::<u16>() {
        Ok(d) if d <= 232 => Ok(d),
        _ => Err("must be a ROS domain id, a whole number from 0 to 232".to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_that_make_no_sense_are_refused_and_sensible_ones_kept() {
        assert_eq!(count::<1, MAX_JOBS>("8"), Ok(8));
        for bad in ["0", "100000", "-1", "2.5", "nan", ""] {
            assert!(count::<1, MAX_JOBS>(bad).is_err(), "{bad}");
        }
        assert_eq!(seconds("90"), Ok(90.0));
        for bad in ["nan", "inf", "-inf", "-1", "0", "1e300"] {
            assert!(seconds(bad).is_err(), "{bad}");
        }
        assert_eq!(open_probability("0.5"), Ok(0.5));
        for bad in ["-0.5", "0", "1", "nan"] {
            assert!(open_probability(bad).is_err(), "{bad}");
        }
        assert_eq!(budget("100000"), Ok(100_000));
        assert!(budget("100001").is_err() && budget("0").is_err());
        assert_eq!(domain_id("232"), Ok(232));
        assert!(domain_id("233").is_err());
        assert!(rate_hz("1001").is_err() && gsd_mm("0").is_err());
    }
}
