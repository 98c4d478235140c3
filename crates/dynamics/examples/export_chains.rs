//! Writes the models of the dynamics timing table as plain-text chain files for the Pinocchio
//! C++ anchor (bench/pinocchio/pin_bench.cpp, format in its header): the paper's 5R arm
//! (fixtures/sirts.json), the UR5 and the Panda from their URDFs (chain reduced to base → tip
//! with the same tips as fixtures/reference/mint_real_robots.py, fixed joints folded — the chain
//! exactly as ftarm holds it) and the seeded random revolute chains of the scaling bench
//! (n = 6, 7, 12, 24, seed 2026 + n). Each file ends with ftarm's RNEA at one state, which the
//! C++ program checks, so that both sides time the same model. The random chains are also
//! written as robot files, `OUT_DIR/randomN.json`, for `cargo xtask bench --robot` (the other
//! three are in fixtures/: sirts.json and robots/{ur5,panda}_assumed_motors.json).
//!
//! Run: `cargo run --release -p ftarm-dynamics --example export_chains -- OUT_DIR`

#[path = "../tests/common/chain.rs"]
mod chain;

use ftarm_dynamics::{Data, Model, rnea};
use ftarm_kinematics::{ChainSelection, Robot, load};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn main() {
    let out = match std::env::args().nth(1) {
        Some(d) => PathBuf::from(d),
        None => {
            eprintln!("error: usage: export_chains OUT_DIR");
            std::process::exit(2);
        }
    };
    if let Err(e) = run(&out) {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

fn run(out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
    let urdf = |file: &str, tip: &str| -> Result<Robot, Box<dyn std::error::Error>> {
        let sel = ChainSelection {
            base: None,
            tip: Some(tip.to_owned()),
        };
        Ok(load(fixtures.join("robots").join(file), &sel)?.robot)
    };
    let mut models = vec![
        (
            "sirts5r".to_owned(),
            Robot::from_file(fixtures.join("sirts.json"))?,
        ),
        ("ur5".to_owned(), urdf("ur5_robot.urdf", "tool0")?),
        ("panda".to_owned(), urdf("panda.urdf", "panda_hand_tcp")?),
    ];
    std::fs::create_dir_all(out)?;
    for n in [6usize, 7, 12, 24] {
        let seed = 2026 + n as u64;
        std::fs::write(
            out.join(format!("random{n}.json")),
            chain::random_chain_json(n, seed),
        )?;
        models.push((format!("random{n}"), chain::random_chain(n, seed)));
    }
    for (name, robot) in &models {
        let path = out.join(format!("{name}.chain"));
        std::fs::write(&path, chain_file(name, robot)?)?;
        println!("{}", path.display());
    }
    Ok(())
}

/// The chain file of `robot` (format: bench/pinocchio/pin_bench.cpp).
fn chain_file(name: &str, robot: &Robot) -> Result<String, Box<dyn std::error::Error>> {
    let chain = robot.chain();
    let n = chain.dof();
    let g = robot.gravity();
    let mut s = String::new();
    writeln!(s, "name {name}")?;
    writeln!(s, "gravity {:?} {:?} {:?}", g.x, g.y, g.z)?;
    writeln!(s, "joints {n}")?;
    for (j, joint) in chain.joints().iter().enumerate() {
        let link = robot
            .link(j)
            .ok_or_else(|| format!("{name}: joint {} has no link parameters", j + 1))?;
        let r = joint.placement.rotation.to_rotation_matrix();
        let r = r.matrix();
        let p = joint.placement.translation.vector;
        let a = joint.axis.into_inner();
        let i = link.inertia;
        let mut vals: Vec<f64> = Vec::with_capacity(25);
        for row in 0..3 {
            for col in 0..3 {
                vals.push(r[(row, col)]);
            }
        }
        vals.extend([p.x, p.y, p.z, a.x, a.y, a.z, link.mass]);
        vals.extend([link.com.x, link.com.y, link.com.z]);
        vals.extend([
            i[(0, 0)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 1)],
            i[(1, 2)],
            i[(2, 2)],
        ]);
        let line: Vec<String> = vals.iter().map(|x| format!("{x:?}")).collect();
        writeln!(s, "{}", line.join(" "))?;
    }
    // ftarm's RNEA at one state, for the C++ side to check that it holds the same model.
    let model = Model::new(robot)?;
    let mut data = Data::new(&model);
    let q: Vec<f64> = (0..n).map(|j| 0.3 + 0.17 * j as f64).collect();
    let qd: Vec<f64> = (0..n).map(|j| 0.5 - 0.11 * j as f64).collect();
    let qdd: Vec<f64> = (0..n).map(|j| -0.2 + 0.07 * j as f64).collect();
    let tau = rnea(&model, &mut data, &q, &qd, &qdd).clone();
    let all: Vec<String> = q
        .iter()
        .chain(&qd)
        .chain(&qdd)
        .chain(tau.iter())
        .map(|x| format!("{x:?}"))
        .collect();
    writeln!(s, "check {}", all.join(" "))?;
    Ok(s)
}
