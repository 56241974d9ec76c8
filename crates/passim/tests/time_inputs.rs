//! The oscillator bank gives the same inputs as evaluating each signal on its own.

use approx::assert_relative_eq;
use passim::sim::TimeInputs;
use passim::Scenario;

#[test]
fn bank_matches_the_signals_evaluated_one_by_one() {
    let path = format!("{}/../../scenarios/paper.toml", env!("CARGO_MANIFEST_DIR"));
    let sc = Scenario::from_toml(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
    for run in &sc.runs {
        let plant = sc.plant(run);
        let bank = TimeInputs::new(&plant, &sc.reference).unwrap();
        let rates = sc.reference.wheel_rates(&plant.robot.geometry);
        let (mut after, mut acting) = (0usize, 0usize);
        for k in 0..3000 {
            let t = k as f64 * 0.0103;
            let got = bank.at(t);
            let r = sc.reference.sample(t, rates);
            assert_relative_eq!(got.reference.eta, r.eta, epsilon = 1e-12, max_relative = 1e-12);
            assert_relative_eq!(got.reference.v, r.v, epsilon = 1e-12, max_relative = 1e-12);
            assert_relative_eq!(got.reference.a, r.a, epsilon = 1e-12, max_relative = 1e-12);
            assert_relative_eq!(got.dist, plant.disturbance_at(t), epsilon = 1e-12);
            assert_relative_eq!(got.alpha, plant.alpha_at(t), epsilon = 1e-12, max_relative = 1e-12);
            if t >= sc.disturbance.start {
                after += 1;
                acting += usize::from(got.dist.norm() > 1e-3);
            } else {
                assert_eq!(got.dist.norm(), 0.0, "t = {t}");
            }
        }
        // The comparison above is not vacuous: the disturbed runs do see a torque.
        if run.disturbance {
            assert!(acting * 10 > after * 9, "{}: {acting} of {after}", run.name);
        } else {
            assert_eq!(acting, 0, "{}", run.name);
        }
    }
}
