//! The compensator as code for a real-time target: dependency-free C99 (no heap, no
//! `math.h`, a bounded amount of work per sample) and a Rust `const` for this crate, both
//! the discrete law of [`Controller`] with its coefficients baked in. The C repeats
//! [`Controller::step`]'s operations in the same order, so both give the same numbers
//! (to the last bit where the compiler does not contract `a * b + c` into a fused
//! multiply-add; ISO C mode, `cc -std=c99`, does not).

use std::format;
use std::string::String;

use crate::{Controller, MAX_NEWTON};

/// `v` as a C or Rust literal that reads back as exactly `v` (the shortest decimal that
/// round-trips, in exponent form).
fn literal(v: f64) -> String {
    format!("{v:e}")
}

/// `nppf_controller.h`: the interface (state, init, step).
pub fn c_header() -> String {
    "/* nppf_controller.h: the LPPF/NPPF compensator of eq. (2)-(3), written by `nppf export`.\n\
     \x20* Call nppf_controller_init once, then nppf_controller_step once per sample at the\n\
     \x20* sample rate it was exported for (nppf_controller.c). */\n\
     #ifndef NPPF_CONTROLLER_H\n\
     #define NPPF_CONTROLLER_H\n\
     \n\
     /* u: the compensator output, v: its derivative, e: its input x - kappa u^3. */\n\
     typedef struct nppf_controller {\n\
     \x20   double u;\n\
     \x20   double v;\n\
     \x20   double e;\n\
     } nppf_controller;\n\
     \n\
     /* At rest. */\n\
     void nppf_controller_init(nppf_controller *c);\n\
     \n\
     /* One sample: the measured displacement (m) in, the actuator force g1 u (N) out. */\n\
     double nppf_controller_step(nppf_controller *c, double displacement_m);\n\
     \n\
     #endif\n"
        .into()
}

/// `nppf_controller.c`: [`Controller::step`] with `controller`'s coefficients.
pub fn c_source(controller: &Controller) -> String {
    let p = controller.params();
    let [p00, p01, p10, p11] = controller.p;
    let [d0, d1] = controller.d;
    let constants = [
        ("P00", p00),
        ("P01", p01),
        ("P10", p10),
        ("P11", p11),
        ("D0", d0),
        ("D1", d1),
        ("KAPPA", p.kappa),
        ("KAPPA_D0", controller.kd0),
        ("G1", p.g1),
    ];
    let mut s = format!(
        "/* nppf_controller.c: written by `nppf export`. Eq. (2)-(3) sampled at {} Hz:\n\
         \x20* g1 = {} N/m, omega_f = {} rad/s, alpha = {}, kappa = {}.\n\
         \x20* Tustin with prewarping at omega_f as the state update z' = P z + d (e + e'),\n\
         \x20* z = (u, u'); the algebraic loop kappa d0 u^3 + u = q of the cubic solved by\n\
         \x20* Newton's method from q, at most {MAX_NEWTON} iterations (two or three in practice).\n\
         \x20* C99, no heap, no library calls. */\n\
         #include \"nppf_controller.h\"\n\n",
        literal(controller.sample_rate()),
        literal(p.g1),
        literal(p.omega_f),
        literal(p.alpha),
        literal(p.kappa),
    );
    for (name, v) in constants {
        s.push_str(&format!("static const double {name} = {};\n", literal(v)));
    }
    s.push_str(&format!(
        "\n\
         void nppf_controller_init(nppf_controller *c)\n\
         {{\n\
         \x20   c->u = 0.0;\n\
         \x20   c->v = 0.0;\n\
         \x20   c->e = 0.0;\n\
         }}\n\
         \n\
         /* The real root of a u^3 + u = q (a > 0): Newton from q, monotone. */\n\
         static double solve_loop(double a, double q)\n\
         {{\n\
         \x20   double u = q;\n\
         \x20   int i;\n\
         \x20   for (i = 0; i < {MAX_NEWTON}; ++i) {{\n\
         \x20       double u2 = u * u;\n\
         \x20       double du = (a * u2 * u + u - q) / (3.0 * a * u2 + 1.0);\n\
         \x20       double adu, au;\n\
         \x20       u -= du;\n\
         \x20       adu = du < 0.0 ? -du : du;\n\
         \x20       au = u < 0.0 ? -u : u;\n\
         \x20       if (adu <= 1e-9 * au || du != du) {{\n\
         \x20           break;\n\
         \x20       }}\n\
         \x20   }}\n\
         \x20   return u;\n\
         }}\n\
         \n\
         double nppf_controller_step(nppf_controller *c, double displacement_m)\n\
         {{\n\
         \x20   double x = displacement_m;\n\
         \x20   double w0 = P00 * c->u + P01 * c->v + D0 * c->e;\n\
         \x20   double w1 = P10 * c->u + P11 * c->v + D1 * c->e;\n\
         \x20   double q = w0 + D0 * x;\n\
         \x20   double u = KAPPA_D0 == 0.0 ? q : solve_loop(KAPPA_D0, q);\n\
         \x20   double e = x - KAPPA * u * u * u;\n\
         \x20   c->v = w1 + D1 * e;\n\
         \x20   c->u = u;\n\
         \x20   c->e = e;\n\
         \x20   return G1 * u;\n\
         }}\n"
    ));
    s
}

/// `nppf_controller.rs`: the design as constants for this crate
/// (`Controller::new(PARAMS, SAMPLE_RATE_HZ)`).
pub fn rust_source(controller: &Controller) -> String {
    let p = controller.params();
    format!(
        "// Written by `nppf export`: Controller::new(PARAMS, SAMPLE_RATE_HZ) of nppf-controller\n\
         // runs the same discrete law as nppf_controller.c.\n\
         pub const PARAMS: nppf_controller::Params = nppf_controller::Params {{\n\
         \x20   g1: {},\n\
         \x20   omega_f: {},\n\
         \x20   alpha: {},\n\
         \x20   kappa: {},\n\
         }};\n\
         pub const SAMPLE_RATE_HZ: f64 = {};\n",
        literal(p.g1),
        literal(p.omega_f),
        literal(p.alpha),
        literal(p.kappa),
        literal(controller.sample_rate()),
    )
}

impl Controller {
    /// The discrete coefficients: `P` (row-major), `d` and `kappa d_0` of the crate docs.
    pub fn coefficients(&self) -> ([f64; 4], [f64; 2], f64) {
        (self.p, self.d, self.kd0)
    }
}
