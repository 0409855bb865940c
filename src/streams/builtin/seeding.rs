//! Seeds of built-in stream calls: the context's seed mixed with the call's inputs.
//!
//! Two calls with the same seed and the same inputs draw the same samples, whatever else was
//! called before, in which order, on which thread, or whether the call came alone or in a
//! batch; calls on different inputs draw independent samples.

use crate::geometry::Pose;
use crate::robot::derive_seed;
use crate::streams::value::Value;

/// FNV-1a, 64 bit: a stable byte hash (unlike `std`'s hasher, fixed across Rust releases).
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }

    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    fn tag(&mut self, tag: u8) {
        self.bytes(&[tag]);
    }

    fn numbers(&mut self, xs: &[f64]) {
        self.bytes(&(xs.len() as u64).to_le_bytes());
        for x in xs {
            // +0 and −0 are the same input.
            let x = if *x == 0.0 { 0.0 } else { *x };
            self.bytes(&x.to_bits().to_le_bytes());
        }
    }

    fn pose(&mut self, pose: &Pose) {
        let t = pose.translation.vector;
        let q = pose.rotation.coords;
        self.numbers(&[t.x, t.y, t.z, q.x, q.y, q.z, q.w]);
    }

    fn value(&mut self, value: &Value) {
        match value {
            Value::Symbol(s) => {
                self.tag(1);
                self.bytes(&(s.len() as u64).to_le_bytes());
                self.bytes(s.as_bytes());
            }
            Value::Pose(p) => {
                self.tag(2);
                self.pose(p);
            }
            Value::Grasp(g) => {
                self.tag(3);
                self.pose(&g.object_from_tcp);
                self.numbers(&[g.approach_distance, g.width]);
                self.tag(g.kind as u8);
            }
            Value::Conf(q) => {
                self.tag(4);
                self.numbers(q);
            }
            Value::Trajectory(t) => {
                self.tag(5);
                self.numbers(&t.times);
                for w in &t.waypoints {
                    self.numbers(w);
                }
            }
            Value::Viewpoint(v) => {
                self.tag(6);
                self.pose(&v.viewpoint.pose);
                self.numbers(&[
                    v.viewpoint.look_at.x,
                    v.viewpoint.look_at.y,
                    v.viewpoint.look_at.z,
                ]);
                self.numbers(&v.conf);
            }
            Value::Number(x) => {
                self.tag(7);
                self.numbers(&[*x]);
            }
            Value::Custom { kind, data } => {
                self.tag(8);
                self.bytes(&kind.to_le_bytes());
                self.numbers(data);
            }
        }
    }
}

/// The seed of one call: `seed` mixed with a stable hash of `inputs` (and of the stream's
/// name, so two streams on the same inputs do not draw the same numbers).
pub(crate) fn call_seed(seed: u64, stream: &str, inputs: &[Value]) -> u64 {
    let mut hash = Fnv::new();
    hash.bytes(stream.as_bytes());
    for value in inputs {
        hash.value(value);
    }
    derive_seed(seed, hash.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_depend_on_seed_stream_and_inputs_only() {
        let a = [Value::Symbol("box".into()), Value::Number(1.0)];
        let b = [Value::Symbol("box".into()), Value::Number(2.0)];
        assert_eq!(call_seed(7, "s", &a), call_seed(7, "s", &a));
        assert_ne!(call_seed(7, "s", &a), call_seed(8, "s", &a));
        assert_ne!(call_seed(7, "s", &a), call_seed(7, "t", &a));
        assert_ne!(call_seed(7, "s", &a), call_seed(7, "s", &b));
        // The symbol's length is hashed, so ("ab", "c") and ("a", "bc") differ.
        let split1 = [Value::Symbol("ab".into()), Value::Symbol("c".into())];
        let split2 = [Value::Symbol("a".into()), Value::Symbol("bc".into())];
        assert_ne!(call_seed(0, "s", &split1), call_seed(0, "s", &split2));
        assert_eq!(
            call_seed(0, "s", &[Value::Number(0.0)]),
            call_seed(0, "s", &[Value::Number(-0.0)])
        );
    }
}
