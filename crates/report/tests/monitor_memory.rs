//! The `monitor` command's memory is bounded: the log is streamed and the residuals CSV is
//! streamed into a staging file, so the peak of the bytes allocated while a log is replayed
//! and written does not grow with the log's length. dhat's counting allocator (this test
//! binary's own, without the libtest harness, whose threads allocate when they like) measures
//! the peak of the live heap bytes during `monitor_into` on minted logs
//! of 20 000 and 100 000 samples in each text format (a CSV with a column map, a UR RTDE
//! recording, a Franka log). Were the residuals held in memory (about 20 bytes a value, 13
//! values a row) the longer log would need some 20 MB more; were the log held as a table,
//! 15 MB more.

use ftarm_kinematics::Robot;
use ftarm_log::InputKind;
use ftarm_report::monitor::{LogFormat, LogSource, MonitorConfig, monitor_into};
use std::io::Write;
use std::path::{Path, PathBuf};

#[global_allocator]
static ALLOC: dhat::Alloc = dhat::Alloc;

fn main() {
    the_peak_heap_does_not_grow_with_the_log();
    println!("monitor_memory: ok");
}

/// Peak live heap bytes while `f` runs (dhat's counting allocator in testing mode, one
/// profiler per call: its peak is that call's).
fn peak_during(f: impl FnOnce()) -> usize {
    let profiler = dhat::Profiler::builder().testing().build();
    f();
    let peak = dhat::HeapStats::get().max_bytes;
    drop(profiler);
    peak
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "ftarm-monitor-memory-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A smooth motion of `n` joints at 1 kHz: t, q, q̇ and a torque per sample.
fn motion(k: usize, n: usize) -> (f64, Vec<f64>, Vec<f64>, Vec<f64>) {
    let t = k as f64 * 1e-3;
    let q = (0..n).map(|j| 0.3 * (1.1 * t + j as f64).sin()).collect();
    let qd = (0..n).map(|j| 0.33 * (1.1 * t + j as f64).cos()).collect();
    let tau = (0..n).map(|j| 5.0 * (0.7 * t + j as f64).sin()).collect();
    (t, q, qd, tau)
}

fn line(w: &mut impl Write, t: f64, parts: &[&Vec<f64>]) {
    write!(w, "{t:.3}").unwrap();
    for p in parts {
        for x in p.iter() {
            write!(w, ",{x:.7}").unwrap();
        }
    }
    writeln!(w).unwrap();
}

/// A CSV for the column map `time=t[s]; joints=…; q=q_{j}[rad]; qd=qd_{j}[rad/s]; input=tau_{j}[N·m]`.
fn mint_csv(path: &Path, joints: &[&str], samples: usize) {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut head = vec!["t".to_string()];
    for p in ["q", "qd", "tau"] {
        head.extend(joints.iter().map(|j| format!("{p}_{j}")));
    }
    writeln!(w, "{}", head.join(",")).unwrap();
    for k in 0..samples {
        let (t, q, qd, tau) = motion(k, joints.len());
        line(&mut w, t, &[&q, &qd, &tau]);
    }
}

/// A ur_rtde recording of 6 joints, the target moment as the input.
fn mint_rtde(path: &Path, samples: usize) {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut head = vec!["timestamp".to_string()];
    for p in ["actual_q", "actual_qd", "target_moment"] {
        head.extend((0..6).map(|k| format!("{p}_{k}")));
    }
    writeln!(w, "{}", head.join(",")).unwrap();
    for k in 0..samples {
        let (t, q, qd, tau) = motion(k, 6);
        line(&mut w, t, &[&q, &qd, &tau]);
    }
}

/// A Franka log folder in Gaz et al.'s layout (one value per line, 7 per sample).
fn mint_franka(dir: &Path, samples: usize) {
    std::fs::create_dir_all(dir).unwrap();
    let file = |s: &str| {
        std::io::BufWriter::new(std::fs::File::create(dir.join(format!("log_{s}.txt"))).unwrap())
    };
    let (mut ft, mut fq, mut fd, mut fu) = (
        file("time"),
        file("positions"),
        file("velocity"),
        file("torques"),
    );
    for k in 0..samples {
        let (t, q, qd, tau) = motion(k, 7);
        writeln!(ft, "{t:.3}").unwrap();
        for j in 0..7 {
            writeln!(fq, "{:.7}", q[j]).unwrap();
            writeln!(fd, "{:.7}", qd[j]).unwrap();
            writeln!(fu, "{:.7}", tau[j]).unwrap();
        }
    }
}

fn root() -> PathBuf {
    ftarm_report::repo_root()
}

/// Peak bytes of `monitor_into` on the log `src` (into a fresh folder), and the samples read.
fn run(robot: &str, src: &LogSource, out: &Path) -> (usize, usize) {
    let path = root().join("fixtures/robots").join(robot);
    let robot = Robot::from_file(&path).unwrap();
    let mut samples = 0;
    let peak = peak_during(|| {
        let w = monitor_into(&robot, &path, src, &MonitorConfig::default(), out).unwrap();
        samples = w.summary.samples;
    });
    assert!(out.join("residuals.csv").is_file());
    (peak, samples)
}

/// The peak of the long log is the short one's within `slack` bytes, and under 8 MiB.
fn bounded(what: &str, short: (usize, usize), long: (usize, usize)) {
    println!(
        "{what}: peak heap {} B for {} samples, {} B for {} samples",
        short.0, short.1, long.0, long.1
    );
    assert_eq!((short.1, long.1), (20_000, 100_000), "{what}");
    let slack = 64 << 10;
    assert!(
        long.0 <= short.0 + slack,
        "{what}: the peak grew with the log: {short:?} → {long:?}"
    );
    assert!(short.0 < 8 << 20, "{what}: {} B", short.0);
}

fn the_peak_heap_does_not_grow_with_the_log() {
    let dir = scratch("all");
    let ur = [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ];
    let map = format!(
        "time=t[s]; joints={}; q=q_{{j}}[rad]; qd=qd_{{j}}[rad/s]; input=tau_{{j}}[N·m]",
        ur.join(",")
    );
    let mut peaks = Vec::new();
    for n in [20_000, 100_000] {
        let csv = dir.join(format!("map-{n}.csv"));
        mint_csv(&csv, &ur, n);
        let src = LogSource {
            path: csv,
            columns: Some(map.clone()),
            ..Default::default()
        };
        peaks.push(run("ur5.json", &src, &dir.join(format!("out-csv-{n}"))));
    }
    bounded("CSV with a column map", peaks[0], peaks[1]);
    let mut peaks = Vec::new();
    for n in [20_000, 100_000] {
        let rtde = dir.join(format!("rtde-{n}.csv"));
        mint_rtde(&rtde, n);
        let src = LogSource {
            path: rtde,
            format: Some(LogFormat::UrRtde),
            input: Some(InputKind::Torque),
            ..Default::default()
        };
        peaks.push(run("ur5.json", &src, &dir.join(format!("out-rtde-{n}"))));
    }
    bounded("UR RTDE", peaks[0], peaks[1]);
    let mut peaks = Vec::new();
    for n in [20_000, 100_000] {
        let folder = dir.join(format!("franka-{n}"));
        mint_franka(&folder, n);
        let src = LogSource {
            path: folder,
            ..Default::default()
        };
        peaks.push(run(
            "panda.json",
            &src,
            &dir.join(format!("out-franka-{n}")),
        ));
    }
    bounded("Franka", peaks[0], peaks[1]);
    let _ = std::fs::remove_dir_all(&dir);
}
