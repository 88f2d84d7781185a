use model_symbolic::*;
fn p(s: &str) -> Expr {
    Expr::sym(Symbol::param(s))
}
fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2);
    let segs = (1..=n)
        .map(|i| SegmentSpec {
            name: format!("s{i}"),
            length: p(&format!("L{i}")),
            mass: p(&format!("m{i}")),
            com: p(&format!("C{i}")),
            inertia: p(&format!("I{i}")),
            inertia_reference: InertiaReference::ProximalJoint,
        })
        .collect();
    let spec = ChainSpec {
        name: "Leg".into(),
        gravity: p("g"),
        segments: segs,
    };
    let t = std::time::Instant::now();
    let m = derive(&spec);
    let prog = codegen::build_program(&m);
    let eqs = equations::printed_equations(&m);
    let dt = t.elapsed();
    print!("{}", equations::render_text(&eqs));
    eprintln!(
        "derive+lower+print: {:?}; prelude {} ops",
        dt,
        prog.prelude.len()
    );
    for f in &prog.functions {
        eprintln!("{}: {} ops, {} trig", f.name, f.body.len(), f.trig_count());
    }
}
