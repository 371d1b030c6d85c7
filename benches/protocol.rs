//! The process protocol's overhead per frame (target ≤ 50 µs for a localizer): one
//! predict + update + estimate through an `exec:` localizer served by a trivial client
//! (`fieldsim protocol --trivial-client`, which answers every frame with the start pose),
//! beside the built-in `odometry` doing the same step in-process. The difference is what
//! the protocol costs: serialising the frame (three landmark percepts), two pipe hops,
//! the client's parse and reply, the harness's parse.

use criterion::{Criterion, criterion_group, criterion_main};
use field::{FieldMap, Params, Percept, Percepts, Pose2};
use localization::Localizer;
use robot::RobotSetup;
use std::io::Write as _;

fn protocol(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("fieldsim-bench-protocol-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let script = dir.join("trivial-client.sh");
    {
        let mut f = std::fs::File::create(&script).expect("the client script");
        writeln!(
            f,
            "#!/bin/sh\nexec '{}' protocol --trivial-client",
            env!("CARGO_BIN_EXE_fieldsim")
        )
        .expect("write the client script");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755))
            .expect("chmod the client script");
    }
    let field = FieldMap::four_legged_2007();
    let landmarks = field.landmarks();
    let params = Params::new();
    let setup = RobotSetup::example(&field, &landmarks, Pose2::new(-1.5, 0.0, 0.0), &params);
    let mut percepts = Percepts::default();
    for (i, l) in landmarks.iter().take(3).enumerate() {
        percepts.items.push(Percept::of_landmark(
            l,
            1.0 + i as f64,
            0.1 * i as f64,
            true,
        ));
    }
    let odo = Pose2::new(0.01, 0.0, 0.002);
    let name = format!("exec:{}", script.display());
    let mut g = c.benchmark_group("protocol");
    {
        let mut exec = fieldsim::external::ExecLocalizer::start(&name, &setup)
            .expect("the trivial client starts");
        g.bench_function("exec-trivial-client/3-percepts", |b| {
            b.iter(|| {
                exec.predict(&odo);
                exec.update(&percepts);
                exec.estimate()
            })
        });
        assert_eq!(exec.failure(), None);
    }
    let mut builtin = localization::build("odometry", &setup).expect("odometry builds");
    g.bench_function("builtin-odometry/3-percepts", |b| {
        b.iter(|| {
            builtin.predict(&odo);
            builtin.update(&percepts);
            builtin.estimate()
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, protocol);
criterion_main!(benches);
