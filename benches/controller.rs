//! Cost of one control period (10 ms = 10 plant steps) of one car, with and without each
//! reference controller: the controller's share of an env step. `cargo bench --bench controller`.
use criterion::{criterion_group, criterion_main, Criterion};
use halfcar::control::{ControllerConfig, ControllerKind};
use halfcar::model::car::Car;
use halfcar::model::fault::Fault;
use halfcar::model::params::Params;
use halfcar::model::road::RoadSpec;
use std::hint::black_box;

const SUBSTEPS: usize = 10;
const CONTROL_PERIOD: f64 = 0.01;

fn car() -> Car {
    let road = RoadSpec::iso8608("B", 60.0 / 3.6).expect("valid road");
    Car::new(Params::default(), &road, Fault::default(), 1e-3, 1).expect("valid car")
}

fn control_period(c: &mut Criterion) {
    let mut group = c.benchmark_group("control_period");
    let mut plant_only = car();
    group.bench_function("plant_only", |b| {
        b.iter(|| {
            for _ in 0..SUBSTEPS {
                black_box(plant_only.step([0.0, 0.0]));
            }
        })
    });
    for (name, kind) in [
        ("smc", ControllerKind::Smc),
        ("fosmc", ControllerKind::Fosmc),
        ("rbf_fosmc", ControllerKind::RbfFosmc),
        ("rbf_fosmc_ftc", ControllerKind::RbfFosmcFtc),
        ("lqr", ControllerKind::Lqr),
    ] {
        let mut controller = ControllerConfig::defaults(kind).build(CONTROL_PERIOD).expect("valid defaults");
        let mut car = car();
        group.bench_function(name, |b| {
            b.iter(|| {
                let u = controller.command(&car);
                for _ in 0..SUBSTEPS {
                    black_box(car.step(u));
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, control_period);
criterion_main!(benches);
