use halfcar::{car::Car, fault::Fault, linear, params::Params, road::RoadSpec, sim};
fn main() {
    let p = Params::default();
    for m in linear::modes(&p) {
        println!("{m:?}");
    }
    let road = RoadSpec::iso8608("B", 60.0 / 3.6).unwrap();
    let mut acc = [0.0; 6];
    for seed in 0..10 {
        let mut car = Car::new(p.clone(), &road, Fault::default(), 1e-3, seed).unwrap();
        let r = sim::run::<()>(&mut car, 20000, 1, false, |_| Ok([0.0, 0.0])).unwrap();
        for i in 0..6 {
            acc[i] += r.summary.rms[i] / 10.0;
        }
    }
    println!("{acc:?}");
}
