//! The solver's clock: wall time, or the process's CPU time (user + system, all threads), the way
//! SARSOP's `--timeout` counts, so that a time limit means the same on a loaded machine.

use std::cell::Cell;
use std::time::{Duration, Instant};

/// Which time a solver's time limit counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum TimeKind {
    /// Wall-clock time since the solve started (the default): on a loaded machine fewer trials fit.
    #[default]
    Wall,
    /// CPU time of the whole process (user + system of every thread) since the solve started, read
    /// from `/proc/self/stat` (10 ms resolution). With one thread this is what SARSOP's `--timeout`
    /// counts. Where `/proc` is not readable (not Linux) the clock falls back to wall time.
    Cpu,
}

/// The process's CPU time (user + system), when `/proc/self/stat` can be read.
pub(crate) fn process_cpu_time() -> Option<Duration> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which may hold spaces, so split after its closing parenthesis):
    // state is field 3, utime field 14, stime field 15, in clock ticks of USER_HZ = 100 on Linux.
    let rest = &stat[stat.rfind(')')? + 1..];
    let mut fields = rest.split_ascii_whitespace().skip(11);
    let utime: u64 = fields.next()?.parse().ok()?;
    let stime: u64 = fields.next()?.parse().ok()?;
    Some(Duration::from_millis((utime + stime) * 10))
}

/// The time since a solve started, on the chosen clock. CPU time is read at most every 5 ms of wall
/// time (a read costs a few microseconds); in between, the last reading stands.
#[derive(Debug)]
pub(crate) struct SolveClock {
    started: Instant,
    cpu_start: Option<Duration>,
    /// The last CPU reading: (wall instant, CPU time since the start).
    last: Cell<(Instant, Duration)>,
}

const CPU_READ_EVERY: Duration = Duration::from_millis(5);

impl SolveClock {
    pub(crate) fn start(kind: TimeKind) -> Self {
        let started = Instant::now();
        let cpu_start = match kind {
            TimeKind::Wall => None,
            TimeKind::Cpu => process_cpu_time(),
        };
        SolveClock { started, cpu_start, last: Cell::new((started, Duration::ZERO)) }
    }

    /// The time since the start on this clock.
    pub(crate) fn elapsed(&self) -> Duration {
        let Some(cpu0) = self.cpu_start else { return self.started.elapsed() };
        let (at, cpu) = self.last.get();
        if at.elapsed() < CPU_READ_EVERY {
            return cpu;
        }
        let now = process_cpu_time().map_or(cpu, |c| c.saturating_sub(cpu0));
        self.last.set((Instant::now(), now));
        now
    }

    /// Wall-clock time since the start.
    pub(crate) fn wall(&self) -> Duration {
        self.started.elapsed()
    }
}
