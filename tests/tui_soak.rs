//! Soak test of the dashboard: run in a pseudo-terminal at full speed, it enters and leaves
//! every view (help, bifurcation, basins, analysis popup, preset picker, the six control
//! schemes, parameter walks) for `PENDULAB_SOAK_SECS` seconds (default 30) while its resident
//! memory (VmRSS) and thread count (Threads, both from /proc/PID/status) are sampled: after the
//! warm-up (the first half) RSS grows less than 10 % (or 8 MB while the buffers are still
//! filling), stays below 64 MB, and the threads stay bounded; `q` still
//! quits and gives the terminal back (docs/testing.md).
#![cfg(target_os = "linux")]

mod common;

use std::time::{Duration, Instant};

use common::pty::{started, wait_exit, LEAVE_ALTERNATE, PATIENCE, SHOW_CURSOR};

/// One round of keys, each followed by a pause: every view entered and left, every scheme, a
/// walk of the parameters (down, up, right, left), the orbit overlay, reset and clear.
const ROUND: &[&[u8]] = &[
    b"?", b"\x1b", b"D", b"\x1b", b"B", b"\x1b", b"a", b"\x1b", b"p", b"\x1b", b"1", b"2", b"3",
    b"4", b"5", b"6", b"1", b"j", b"l", b"l", b"L", b"h", b"h", b"H", b"k", b"]", b"[", b"o", b"o",
    b"b", b"b", b"n", b"N", b"r", b"c",
];

/// Growth of RSS after the warm-up allowed while the buffers are still filling (kB).
const FILLING_KB: u64 = 8 * 1024;

/// RSS the dashboard never reaches (kB): its buffers at capacity are about 25 MB.
const MAX_RSS_KB: u64 = 64 * 1024;

/// Between two keys.
const PAUSE: Duration = Duration::from_millis(150);

/// (VmRSS in kB, Threads) of process `pid`.
fn sample(pid: u32) -> Option<(u64, u64)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.split_whitespace().next())
            .and_then(|v| v.parse().ok())
    };
    Some((field("VmRSS:")?, field("Threads:")?))
}

#[test]
fn the_dashboard_stays_flat_while_every_view_is_used() {
    let secs: f64 = std::env::var("PENDULAB_SOAK_SECS")
        .map(|s| s.parse().expect("PENDULAB_SOAK_SECS: seconds"))
        .unwrap_or(30.0);
    let total = Duration::from_secs_f64(secs);
    let warm_up = total / 2;
    let (pty, mut child, _) = started();
    let pid = child.id();
    // full speed: past 5000 periods/s to `max`
    for _ in 0..20 {
        pty.write(b"+");
    }
    // the newest output only (the terminal's last words are checked at the end)
    let mut tail = Vec::new();
    let mut samples: Vec<(Duration, u64, u64)> = Vec::new();
    let t = Instant::now();
    let mut last_sample = t - Duration::from_secs(1);
    let mut keys = ROUND.iter().cycle();
    while t.elapsed() < total {
        pty.write(keys.next().unwrap());
        std::thread::sleep(PAUSE);
        pty.drain(&mut tail);
        if tail.len() > 1 << 20 {
            tail.drain(..tail.len() - (1 << 16));
        }
        if last_sample.elapsed() >= Duration::from_secs(1) {
            last_sample = Instant::now();
            let (rss, threads) = sample(pid).expect("the dashboard ended during the soak");
            samples.push((t.elapsed(), rss, threads));
        }
    }
    // out of any overlay, then quit
    pty.write(b"\x1b");
    std::thread::sleep(PAUSE);
    pty.write(b"q");
    let status = wait_exit(&pty, &mut child, &mut tail)
        .unwrap_or_else(|| panic!("q after the soak: no exit within {PATIENCE:?}"));
    let (warm, after): (Vec<_>, Vec<_>) = samples.iter().partition(|s| s.0 < warm_up);
    let max = |v: &[&(Duration, u64, u64)], f: fn(&(Duration, u64, u64)) -> u64| {
        v.iter().map(|s| f(s)).max().unwrap_or(0)
    };
    let (first, last) = (samples[0], *samples.last().unwrap());
    let (warm_rss, warm_threads) = (max(&warm, |s| s.1), max(&warm, |s| s.2));
    let (after_rss, after_threads) = (max(&after, |s| s.1), max(&after, |s| s.2));
    println!(
        "soak {secs} s, {} samples: RSS {} kB at start, {warm_rss} kB (max) in the warm-up, \
         {after_rss} kB (max) after it, {} kB at the end; threads {} at start, {warm_threads} \
         in the warm-up, {after_threads} after it, {} at the end",
        samples.len(),
        first.1,
        last.1,
        first.2,
        last.2
    );
    assert!(status.success(), "q after the soak: {status:?}");
    assert!(!after.is_empty(), "no sample after the warm-up");
    // the buffers (traces, spectrum window, the views' caches) fill to their capacity within the
    // first minutes, about 25 MB in all (a 40-minute run levels off at 24 MB); a short run may
    // still be filling them, so growth up to FILLING_KB is allowed beside the 10 %, and a leak
    // shows as growth past both in a longer run
    let allowed = (warm_rss / 10).max(FILLING_KB);
    assert!(
        after_rss < warm_rss + allowed,
        "RSS grew by more than {allowed} kB after the warm-up: {warm_rss} kB → {after_rss} kB"
    );
    assert!(
        after_rss < MAX_RSS_KB,
        "RSS {after_rss} kB is past {MAX_RSS_KB} kB"
    );
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
    assert!(
        after_threads <= warm_threads.max(2 * cores + 8),
        "threads grew after the warm-up: {warm_threads} → {after_threads}"
    );
    assert!(pty.canonical_with_echo(), "termios not restored");
    assert!(
        tail.windows(LEAVE_ALTERNATE.len())
            .any(|w| w == LEAVE_ALTERNATE),
        "the alternate screen was not left"
    );
    assert!(tail.ends_with(SHOW_CURSOR), "the cursor is not shown");
}
