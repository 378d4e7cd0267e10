//! A Slurm job array of a study on a real single-node Slurm (scripts/slurm-local.sh): `predgait study
//! submit --slurm` writes and submits the array, each task runs `predgait study task`, then
//! `predgait study collect` writes the report. Solves use the deterministic stand-in solver (a test
//! double for `predgait personalize` / `simulate`). Skips (SKIP line) without Slurm/munge or root.

mod support;

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};
use support::*;

fn slurm_local(arg: &str, dir: &std::path::Path) -> std::process::Output {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scripts/slurm-local.sh");
    Command::new(script).arg(arg).env("PREDGAIT_SLURM_DIR", dir).output().expect("run scripts/slurm-local.sh")
}

#[test]
fn slurm_array_runs_study_tasks_to_completion() {
    let name = "slurm_array_runs_study_tasks_to_completion";
    let Some(()) = python_or_skip(name) else { return };
    // one cluster per machine (ports 6817/6818): reuse a running one, else start ours and stop it after
    let cluster = PathBuf::from(std::env::var("PREDGAIT_SLURM_DIR").unwrap_or_else(|_| "/tmp/predgait-slurm".into()));
    let was_running = slurm_local("status", &cluster).status.success();
    if !was_running {
        let o = slurm_local("start", &cluster);
        match o.status.code() {
            Some(0) => {}
            Some(3) => {
                println!("SKIP {name}: {}", String::from_utf8_lossy(&o.stderr).trim());
                return;
            }
            _ => {
                panic!("scripts/slurm-local.sh start failed:\n{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
            }
        }
    }
    let conf = cluster.join("slurm.conf");
    let conf = conf.to_str().unwrap();
    let dir = scratch("slurm");
    let study = write_study(&dir, 1, Some(&["GEN", "W"]));
    let s = study.to_str().unwrap();
    let env = [("SLURM_CONF", conf)];
    let t0 = Instant::now();
    let out = ok(&run(&["study", "submit", s, "--slurm"], &env));
    assert!(out.contains("(4 array tasks)"), "{out}");
    let job = std::fs::read_to_string(dir.join("out/slurm/job_id")).unwrap().trim().to_string();
    loop {
        let q = Command::new("squeue").args(["-h", "-j", &job]).env("SLURM_CONF", conf).output().unwrap();
        if String::from_utf8_lossy(&q.stdout).trim().is_empty() {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(90), "array job {job} still queued/running after 90 s");
        std::thread::sleep(Duration::from_millis(200));
    }
    let secs = t0.elapsed().as_secs_f64();
    for i in 0..4 {
        let log = std::fs::read_to_string(dir.join(format!("out/slurm/task-{i}.out"))).unwrap_or_default();
        assert!(log.contains(&format!("task {i}: ")) && log.contains("converged"), "task {i} output:\n{log}");
    }
    assert_eq!(finished(&dir.join("out")).len(), 4);
    let st = ok(&run(&["study", "status", s], &[]));
    assert!(st.contains("4 of 4 solves finished (4 converged)"), "{st}");
    let rep = ok(&run(&["study", "collect", s], &[]));
    assert!(rep.contains("report/index.html") && dir.join("out/report/P1.html").is_file(), "{rep}");
    println!("Slurm array {job}: 4 tasks finished in {secs:.1} s; collected");
    std::fs::remove_dir_all(&dir).ok();
    if !was_running {
        let o = slurm_local("stop", &cluster);
        assert!(o.status.success(), "slurm-local.sh stop: {}", String::from_utf8_lossy(&o.stderr));
    }
}
