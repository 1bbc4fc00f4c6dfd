//! Writes issue 13's rod as a system file with Matrix Market matrices: `N` unit masses in
//! a fixed-free chain (free end at DOF 0, springs scaled so that ω₁ = 1), Rayleigh
//! damping C = 0.02 M + 0.01 K, a cubic spring and the forcing at DOF 0.
//!
//! ```sh
//! cargo run --release --example rod_chain -- 1000 /tmp/rod   # /tmp/rod/rod_1000.toml, ...
//! cargo run --release -- frf --system /tmp/rod/rod_1000.toml
//! ```
//!
//! Optional third and fourth arguments: the force amplitude (default 0.1) and the cubic
//! coefficient (default 1).

use std::path::PathBuf;

use nppf_engine::matrix_market;
use nppf_engine::sparse::SparseMatrix;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: rod_chain N DIR [FORCE] [CUBIC]";
    let (Some(n), Some(dir)) = (args.first(), args.get(1)) else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let parse = |s: &str, what: &str| -> f64 {
        s.parse().unwrap_or_else(|_| {
            eprintln!("{what}: `{s}` is not a number ({usage})");
            std::process::exit(2)
        })
    };
    let n: usize = match n.parse() {
        Ok(n) if n >= 1 => n,
        _ => {
            eprintln!("N: `{n}` is not a positive integer ({usage})");
            std::process::exit(2)
        }
    };
    let force = args.get(2).map_or(0.1, |s| parse(s, "FORCE"));
    let cubic = args.get(3).map_or(1.0, |s| parse(s, "CUBIC"));
    // Fixed-free chain of N springs k: ω_r = 2 √k sin((2r − 1) π / (2 (2N + 1))).
    let s = (std::f64::consts::PI / (2.0 * (2 * n + 1) as f64)).sin();
    let k = 1.0 / (4.0 * s * s);
    let mut entries = Vec::with_capacity(3 * n);
    for i in 0..n {
        entries.push((i, i, if i == 0 { k } else { 2.0 * k }));
        if i + 1 < n {
            entries.push((i, i + 1, -k));
            entries.push((i + 1, i, -k));
        }
    }
    let stiffness = SparseMatrix::from_triplets(n, &entries).expect("valid chain");
    let mass = SparseMatrix::identity(n);
    let dir = PathBuf::from(dir);
    std::fs::create_dir_all(&dir).expect("create the output folder");
    let name = format!("rod_{n}");
    let write = |file: &str, text: String| {
        std::fs::write(dir.join(file), text).unwrap_or_else(|e| {
            eprintln!("cannot write {}: {e}", dir.join(file).display());
            std::process::exit(1)
        })
    };
    write(&format!("{name}_mass.mtx"), matrix_market::write(&mass));
    write(
        &format!("{name}_stiffness.mtx"),
        matrix_market::write(&stiffness),
    );
    let mut f = vec!["0.0".to_string(); n];
    f[0] = format!("{force:?}");
    write(
        &format!("{name}.toml"),
        format!(
            "# Issue 13's rod: {n} unit masses, fixed-free, omega_1 = 1 (examples/rod_chain.rs)\n\
             mass = \"{name}_mass.mtx\"\n\
             stiffness = \"{name}_stiffness.mtx\"\n\
             damping = {{ rayleigh = [0.02, 0.01] }}\n\
             force = [{}]\n\n\
             [[cubic]]\ndof = 0\nk = {cubic:?}\n\n\
             [analysis]\nharmonics = 5\nomega = [0.6, 1.5]\noutput_dof = 0\n",
            f.join(", ")
        ),
    );
    println!("{}", dir.join(format!("{name}.toml")).display());
}
