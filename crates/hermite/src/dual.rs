//! Hyper-dual numbers in three independent infinitesimals, used to take the exact mixed
//! derivatives of analytic block maps (value, d/du, d/dv, d2/dudv, d/dw, d2/dudw, d2/dvdw,
//! d3/dudvdw) that a tricubic Hermite node needs.
//!
//! A number is `sum_{S subset of {1,2,3}} a_S eps_S` with `eps_i^2 = 0`; component `m` (a bit mask,
//! bit `i` for `eps_{i+1}`) is the mixed partial derivative over the set `m`, which is exactly the
//! CMISS derivative order. Products are subset convolutions; smooth functions are applied with the
//! set-partition form of Faa di Bruno's formula (up to third order).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A hyper-dual number with 8 components indexed by subsets of `{u, v, w}`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual8(pub [f64; 8]);

impl Dual8 {
    /// A constant.
    pub fn constant(x: f64) -> Self {
        let mut a = [0.0; 8];
        a[0] = x;
        Self(a)
    }

    /// The independent variable number `axis` (0, 1, 2) at value `x`.
    pub fn variable(x: f64, axis: usize) -> Self {
        let mut a = [0.0; 8];
        a[0] = x;
        a[1 << axis] = 1.0;
        Self(a)
    }

    /// The value (real part).
    pub fn re(&self) -> f64 {
        self.0[0]
    }

    /// Apply a scalar function given its value and first three derivatives at `re()`.
    pub fn chain(&self, f: [f64; 4]) -> Self {
        let a = &self.0;
        let mut r = [0.0; 8];
        r[0] = f[0];
        for m in 1..8usize {
            let bits: Vec<usize> = (0..3).filter(|b| m >> b & 1 == 1).map(|b| 1 << b).collect();
            r[m] = match bits.len() {
                1 => f[1] * a[m],
                2 => f[1] * a[m] + f[2] * a[bits[0]] * a[bits[1]],
                _ => {
                    let (i, j, k) = (bits[0], bits[1], bits[2]);
                    f[1] * a[m]
                        + f[2] * (a[i] * a[j | k] + a[j] * a[i | k] + a[k] * a[i | j])
                        + f[3] * a[i] * a[j] * a[k]
                }
            };
        }
        Self(r)
    }

    /// Square root.
    pub fn sqrt(self) -> Self {
        let s = self.re().sqrt();
        self.chain([s, 0.5 / s, -0.25 / (s * s * s), 0.375 / (s * s * s * s * s)])
    }

    /// Tangent.
    pub fn tan(self) -> Self {
        let t = self.re().tan();
        let s2 = 1.0 + t * t; // sec^2
        self.chain([t, s2, 2.0 * t * s2, 2.0 * s2 * (1.0 + 3.0 * t * t)])
    }

    /// Sine.
    pub fn sin(self) -> Self {
        let (s, c) = self.re().sin_cos();
        self.chain([s, c, -s, -c])
    }

    /// Cosine.
    pub fn cos(self) -> Self {
        let (s, c) = self.re().sin_cos();
        self.chain([c, -s, -c, s])
    }

    /// Reciprocal.
    pub fn recip(self) -> Self {
        let x = self.re();
        let r = 1.0 / x;
        self.chain([r, -r * r, 2.0 * r * r * r, -6.0 * r * r * r * r])
    }
}

impl Add for Dual8 {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        let mut r = self.0;
        for (a, b) in r.iter_mut().zip(o.0) {
            *a += b;
        }
        Self(r)
    }
}

impl Sub for Dual8 {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        let mut r = self.0;
        for (a, b) in r.iter_mut().zip(o.0) {
            *a -= b;
        }
        Self(r)
    }
}

impl Neg for Dual8 {
    type Output = Self;
    fn neg(self) -> Self {
        Self(self.0.map(|a| -a))
    }
}

impl Mul for Dual8 {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let (a, b) = (&self.0, &o.0);
        let mut r = [0.0; 8];
        for m in 0..8usize {
            // sum over subsets s of m
            let mut s = m;
            loop {
                r[m] += a[s] * b[m & !s];
                if s == 0 {
                    break;
                }
                s = (s - 1) & m;
            }
        }
        Self(r)
    }
}

impl Div for Dual8 {
    type Output = Self;
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn div(self, o: Self) -> Self {
        self * o.recip()
    }
}

impl Add<f64> for Dual8 {
    type Output = Self;
    fn add(self, o: f64) -> Self {
        let mut r = self.0;
        r[0] += o;
        Self(r)
    }
}

impl Sub<f64> for Dual8 {
    type Output = Self;
    fn sub(self, o: f64) -> Self {
        let mut r = self.0;
        r[0] -= o;
        Self(r)
    }
}

impl Mul<f64> for Dual8 {
    type Output = Self;
    fn mul(self, o: f64) -> Self {
        Self(self.0.map(|a| a * o))
    }
}

impl Mul<Dual8> for f64 {
    type Output = Dual8;
    fn mul(self, o: Dual8) -> Dual8 {
        o * self
    }
}

impl Add<Dual8> for f64 {
    type Output = Dual8;
    fn add(self, o: Dual8) -> Dual8 {
        o + self
    }
}

impl Sub<Dual8> for f64 {
    type Output = Dual8;
    fn sub(self, o: Dual8) -> Dual8 {
        -o + self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixed_derivatives_of_a_product_expression() {
        // f = sqrt(u^2 v + tan(w) u) / (1 + v w)
        let (u0, v0, w0) = (0.7, 1.3, 0.4);
        let f = |u: Dual8, v: Dual8, w: Dual8| (u * u * v + w.tan() * u).sqrt() / (1.0 + v * w);
        let d = f(
            Dual8::variable(u0, 0),
            Dual8::variable(v0, 1),
            Dual8::variable(w0, 2),
        );
        let g = |u: f64, v: f64, w: f64| (u * u * v + w.tan() * u).sqrt() / (1.0 + v * w);
        let h = 1e-3;
        // d3/dudvdw by central differences
        let mut fd = 0.0;
        for (su, sv, sw) in itertools(h) {
            fd += su.signum() * sv.signum() * sw.signum() * g(u0 + su, v0 + sv, w0 + sw);
        }
        fd /= 8.0 * h * h * h;
        assert!((fd - d.0[7]).abs() < 1e-5, "{fd} vs {}", d.0[7]);
        let fdu = (g(u0 + 1e-6, v0, w0) - g(u0 - 1e-6, v0, w0)) / 2e-6;
        assert!((fdu - d.0[1]).abs() < 1e-8);
        let fdvw = (g(u0, v0 + h, w0 + h) - g(u0, v0 + h, w0 - h) - g(u0, v0 - h, w0 + h)
            + g(u0, v0 - h, w0 - h))
            / (4.0 * h * h);
        assert!((fdvw - d.0[6]).abs() < 1e-5);
    }

    fn itertools(h: f64) -> Vec<(f64, f64, f64)> {
        let mut v = Vec::new();
        for a in [-h, h] {
            for b in [-h, h] {
                for c in [-h, h] {
                    v.push((a, b, c));
                }
            }
        }
        v
    }
}
