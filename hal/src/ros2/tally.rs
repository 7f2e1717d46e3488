//! [`Tally`]: every refused message counted, and logged without flooding the log. A sensor that
//! sends malformed messages sends them at its full rate (50 poses a second); one warning per
//! message would bury everything else, so the first of a burst is logged in full and then at
//! most one line per [`REPORT_INTERVAL`] says how many more came and the latest reason.

use std::fmt::Display;
use std::time::{Duration, Instant};

/// The shortest time between two log lines of one tally.
pub(crate) const REPORT_INTERVAL: Duration = Duration::from_secs(1);

/// Counts one kind of event on one topic (refused messages, untrusted stamps) and logs them as
/// warnings, rate-limited; what is left unlogged is logged when the tally is dropped.
#[derive(Debug)]
pub(crate) struct Tally {
    /// The topic (or service) the events happen on.
    topic: String,
    /// What happens, as the log lines say it after the topic (`refused`).
    event: &'static str,
    count: usize,
    /// Events since the last log line (not logged one by one).
    unlogged: usize,
    last_logged: Option<Instant>,
    last_reason: Option<String>,
}

impl Tally {
    /// A tally of `event` on `topic`; its log lines read `<topic>: <event>: <reason>`.
    pub(crate) fn new(topic: &str, event: &'static str) -> Self {
        Self {
            topic: topic.to_string(),
            event,
            count: 0,
            unlogged: 0,
            last_logged: None,
            last_reason: None,
        }
    }

    /// The topic the events happen on.
    pub(crate) fn topic(&self) -> &str {
        &self.topic
    }

    /// Events so far.
    pub(crate) fn count(&self) -> usize {
        self.count
    }

    /// The reason given with the latest event.
    pub(crate) fn last_reason(&self) -> Option<&str> {
        self.last_reason.as_deref()
    }

    /// Counts one event and logs it, unless a line was logged less than [`REPORT_INTERVAL`]
    /// ago (the next line then says how many were not logged).
    pub(crate) fn record(&mut self, why: impl Display) {
        self.count += 1;
        self.last_reason = Some(why.to_string());
        let due = self
            .last_logged
            .is_none_or(|t| t.elapsed() >= REPORT_INTERVAL);
        if due {
            self.report();
        } else {
            self.unlogged += 1;
        }
    }

    fn report(&mut self) {
        let why = self.last_reason.as_deref().unwrap_or("no reason given");
        if self.unlogged == 0 {
            tracing::warn!(
                "{}: {}: {why} ({} so far)",
                self.topic,
                self.event,
                self.count
            );
        } else {
            tracing::warn!(
                "{}: {}: {why} ({} more since the last report, {} so far)",
                self.topic,
                self.event,
                self.unlogged,
                self.count
            );
        }
        self.unlogged = 0;
        self.last_logged = Some(Instant::now());
    }
}

impl Drop for Tally {
    fn drop(&mut self) {
        if self.unlogged > 0 {
            tracing::warn!(
                "{}: {}: {} more not logged one by one, {} in all; the latest: {}",
                self.topic,
                self.event,
                self.unlogged,
                self.count,
                self.last_reason.as_deref().unwrap_or("no reason given")
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Tally;

    #[test]
    fn every_event_is_counted_though_a_burst_is_logged_once() {
        let mut t = Tally::new("/topic", "refused");
        for i in 0..25 {
            t.record(format!("bad message {i}"));
        }
        assert_eq!(t.count(), 25);
        // The first was logged; the other 24 came within the report interval.
        assert_eq!(t.unlogged, 24);
        assert_eq!(t.last_reason(), Some("bad message 24"));
    }
}
