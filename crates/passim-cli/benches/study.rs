//! The whole paper study through the binary, with and without figures, on one thread
//! and on all cores. Run with `cargo bench -p passim-cli`.

use std::process::Command;

use criterion::{criterion_group, criterion_main, Criterion};

fn study(c: &mut Criterion) {
    let bin = env!("CARGO_BIN_EXE_passim");
    let out = std::env::temp_dir().join(format!("passim-bench-{}", std::process::id()));
    let mut group = c.benchmark_group("paper study");
    group.sample_size(10);
    for (name, extra) in [
        ("1 thread, no figures", &["--threads", "1", "--no-plots"][..]),
        ("1 thread, figures", &["--threads", "1"][..]),
        ("all cores, figures", &[][..]),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let status = Command::new(bin)
                    .args(["paper", "--force", "--out"])
                    .arg(&out)
                    .args(extra)
                    .output()
                    .expect("run passim");
                assert!(status.status.success());
            })
        });
    }
    group.finish();
    let _ = std::fs::remove_dir_all(&out);
}

criterion_group!(benches, study);
criterion_main!(benches);
