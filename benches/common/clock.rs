//! The clock of the criterion benches: wall time (criterion's default), or with
//! `HALFCAR_BENCH_CLOCK=cpu` the process's CPU time (`CLOCK_PROCESS_CPUTIME_ID`, every thread),
//! which on a machine shared with other jobs leaves out the time the bench was descheduled
//! (what remains of the other jobs is their pressure on the shared caches).
use criterion::measurement::{Measurement, ValueFormatter};
use criterion::Throughput;
use std::time::Duration;

/// Process CPU time as a criterion measurement.
pub struct CpuTime;

/// The process's CPU time so far.
fn cpu_now() -> Duration {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant the kernel knows.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_PROCESS_CPUTIME_ID) failed");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

impl Measurement for CpuTime {
    type Intermediate = Duration;
    type Value = Duration;

    fn start(&self) -> Duration {
        cpu_now()
    }
    fn end(&self, start: Duration) -> Duration {
        cpu_now().saturating_sub(start)
    }
    fn add(&self, a: &Duration, b: &Duration) -> Duration {
        *a + *b
    }
    fn zero(&self) -> Duration {
        Duration::ZERO
    }
    fn to_f64(&self, v: &Duration) -> f64 {
        v.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &Nanoseconds
    }
}

/// Values in ns, shown in ns/µs/ms/s; throughput in elements (or bytes) per second.
struct Nanoseconds;

impl ValueFormatter for Nanoseconds {
    fn scale_values(&self, ns: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = match ns {
            x if x < 1e3 => (1.0, "ns"),
            x if x < 1e6 => (1e-3, "µs"),
            x if x < 1e9 => (1e-6, "ms"),
            _ => (1e-9, "s"),
        };
        values.iter_mut().for_each(|v| *v *= factor);
        unit
    }

    fn scale_throughputs(&self, _typical: f64, throughput: &Throughput, values: &mut [f64]) -> &'static str {
        let per_iteration = match *throughput {
            Throughput::Bits(n) | Throughput::Bytes(n) | Throughput::BytesDecimal(n) => n,
            Throughput::Elements(n) | Throughput::ElementsAndBytes { elements: n, .. } => n,
        } as f64;
        values.iter_mut().for_each(|v| *v = per_iteration * 1e9 / *v / 1e6);
        "Melem/s"
    }

    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

/// Whether `HALFCAR_BENCH_CLOCK=cpu` asks for CPU time.
pub fn cpu_clock() -> bool {
    std::env::var("HALFCAR_BENCH_CLOCK").is_ok_and(|v| v == "cpu")
}

/// `fn main` running the bench functions `$f` (each generic over the measurement) on the clock
/// [`cpu_clock`] picks.
macro_rules! bench_main {
    ($($f:ident),+ $(,)?) => {
        fn main() {
            if clock::cpu_clock() {
                let mut c = criterion::Criterion::default().with_measurement(clock::CpuTime).configure_from_args();
                $($f(&mut c);)+
                c.final_summary();
            } else {
                let mut c = criterion::Criterion::default().configure_from_args();
                $($f(&mut c);)+
                c.final_summary();
            }
        }
    };
}
