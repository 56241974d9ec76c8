use passim::*;
#[test]
fn timing() {
    let p = Parameters::default();
    let r = MobileManipulator::new(ModelKind::Rigid, p.geometry());
    let q = Vector5::new(0.1, 0.2, 0.3, 0.4, 0.5);
    let v = Vector4::new(1.0, 2.0, 3.0, 4.0);
    let a = p.alpha();
    let n = 20000;
    let t = std::time::Instant::now();
    let mut s = 0.0;
    for _ in 0..n { s += r.forward_dynamics(&q, &v, &a, &v).unwrap()[0]; }
    eprintln!("fd {:?}", t.elapsed() / n);
    let t = std::time::Instant::now();
    for _ in 0..n { s += r.mass_matrix(&q, &a)[0]; }
    eprintln!("mm {:?}", t.elapsed() / n);
    let t = std::time::Instant::now();
    for _ in 0..n { s += r.s_matrix(&q)[0]; }
    eprintln!("s {:?} {s}", t.elapsed() / n);
}
