//! Small 3-vector helpers (the 2-D models embed x–z as [x, 0, z]).

pub(crate) type V3 = [f64; 3];

pub(crate) fn dot(a: &V3, b: &V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn norm(a: &V3) -> f64 {
    libm::sqrt(dot(a, a))
}

pub(crate) fn scale(a: &V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}

pub(crate) fn axpy(a: &V3, k: f64, b: &V3) -> V3 {
    [a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2]]
}
