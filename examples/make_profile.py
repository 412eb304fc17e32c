"""Make the example road profile in examples/profiles/ (synthetic, fixed seed).

    python examples/make_profile.py          # rewrites the two files (byte-identical)

A 75 m longitudinal profile sampled every 25 mm (3001 samples, as a laser profiler
would deliver it): a random background of ISO 8608 class A/B roughness (displacement PSD
G_d(n) = G_d(n0)·(n/n0)^−2, n0 = 0.1 cycle/m, G_d(n0) = 32e-6 m³, the class A/B boundary,
spatial frequencies 0.05–10 cycle/m, harmonic superposition with random phases), with an
irregular pothole starting at x = 40.0 m: 0.8 m long, 35 mm deep at its deepest point,
with an asymmetric bowl (steep entry wall, longer exit ramp) and a rough bottom.

Positions x [m] from the first sample; heights z [m], up positive (the pothole is
negative z). Written as CSV (x_m, z_m) and as one-channel ERD (heights in mm). Nothing
here is measured: the files say so in their headers.
"""

from pathlib import Path

import numpy as np

from dafgen.road.profile import Profile

SEED = 20261214
SPACING = 0.025  # m
LENGTH = 75.0  # m
GD_N0 = 32e-6  # m^3, ISO 8608 class A/B boundary at n0 = 0.1 cycle/m
N0 = 0.1  # cycle/m
BAND = (0.05, 10.0)  # cycle/m
POTHOLE_START, POTHOLE_LENGTH, POTHOLE_DEPTH = 40.0, 0.8, 0.035  # m

HEADER = [
    "dafgen example road profile - SYNTHETIC, not measured.",
    "Made by examples/make_profile.py (numpy default_rng seed 20261214).",
    "Background: ISO 8608 class A/B roughness, G_d(n) = 32e-6 m^3 (n/0.1)^-2, "
    "0.05-10 cycle/m.",
    "Irregular pothole at x = 40.0-40.8 m, 35 mm deep (asymmetric bowl, rough bottom).",
    "x: position [m] from the first sample; z: road height [m], up positive.",
]


def make():
    rng = np.random.default_rng(SEED)
    n = int(round(LENGTH / SPACING))
    x = np.arange(n + 1) * SPACING
    # ISO 8608 background: z = Σ sqrt(2 G_d(n_i) Δn) cos(2π n_i x + φ_i)
    dn = 1.0 / 400.0  # cycle/m: finer than 1/LENGTH so the sum does not repeat
    freqs = np.arange(BAND[0], BAND[1] + dn / 2, dn)
    amp = np.sqrt(2.0 * GD_N0 * (freqs / N0) ** -2 * dn)
    phase = rng.uniform(0.0, 2.0 * np.pi, freqs.size)
    z = np.zeros_like(x)
    for k in range(0, freqs.size, 256):
        z += np.cos(2 * np.pi * np.outer(x, freqs[k:k + 256]) + phase[k:k + 256]) @ \
            amp[k:k + 256]
    # the pothole: an asymmetric bowl on ξ ∈ [0, 1] with a rough bottom
    xi = (x - POTHOLE_START) / POTHOLE_LENGTH
    inside = (xi > 0) & (xi < 1)
    w = xi[inside] ** 0.6  # warped: steep entry wall, longer exit ramp
    bowl = np.sin(np.pi * w) ** 0.7
    rough = np.convolve(rng.normal(0.0, 1.0, bowl.size + 4), np.ones(5) / 5, mode="valid")
    depth = POTHOLE_DEPTH * bowl * (1.0 + 0.08 * rough)
    z[inside] -= depth * (POTHOLE_DEPTH / depth.max())
    z -= z[0]
    return Profile.from_samples(np.round(x, 9), np.round(z, 7),
                                name="example pothole on ISO 8608 A/B")


def main():
    out = Path(__file__).resolve().parent / "profiles"
    out.mkdir(exist_ok=True)
    prof = make()
    prof.write_csv(out / "pothole_iso_ab.csv", header_lines=HEADER)
    prof.write_erd(out / "pothole_iso_ab.erd", units="mm", comments=HEADER, digits=8,
                   title="dafgen example road profile (SYNTHETIC): pothole on ISO 8608 A/B")
    print(f"wrote {out}/pothole_iso_ab.csv and .erd: {len(prof)} samples, "
          f"z {prof.z.min() * 1e3:.1f}…{prof.z.max() * 1e3:.1f} mm")


if __name__ == "__main__":
    main()
