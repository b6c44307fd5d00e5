"""The lab's measurement chain (Sec. III.A) as pure functions on arrays.

instrument: exact readings -> encoder counts, F/T sensor with noise and quantisation
pipeline:   raw wrench -> minus gravity + inertia (Newton-Euler on the encoder kinematics and
            the wing's nominal mass properties) -> online first-order low-pass -> offline
            zero-phase Butterworth at 15 f -> wing frame -> beat average

Every stage after the instrument works on whole beats of a periodic steady state, so the
filters treat the record as periodic (no edge transients): the causal online filter is warmed
up on the last beat and the zero-phase filter runs over the record padded by one beat on each
side with its own periodic continuation.
"""
from __future__ import annotations

import math

import numpy as np

from mjflap.aero import WingWrench
from mjflap.geometry.frames import wing_angular_acceleration, wing_angular_velocity, wing_to_world
from mjflap.geometry.kinematics import WingMotion
from mjflap.geometry.mass import MassProperties
from mjflap.lab import iir

GRAVITY = 9.81  # m/s^2, as in the MJCF <option gravity>

ENCODER_COUNTS = 2**16
"""Optical encoder counts per revolution (16-bit): resolution 2 pi / 65536 rad = 0.0055 deg."""
ENCODER_RESOLUTION = 2.0 * math.pi / ENCODER_COUNTS

FORCE_RESOLUTION = 0.0031       # N, Nano17 (Sec. III.A)
TORQUE_RESOLUTION = 0.0156e-3   # N m (0.0156 N mm, Sec. III.A)
FORCE_NOISE = 0.5 * FORCE_RESOLUTION
TORQUE_NOISE = 0.5 * TORQUE_RESOLUTION
"""1-sigma white noise added before quantisation: ATI quotes resolution as the smallest
noise-limited step, so we take the noise as half of it."""

ONLINE_CUTOFF_HZ = 1000.0
"""The online first-order filter (Sec. III.A does not give it; an anti-alias at ~270 f)."""
OFFLINE_CUTOFF_BEATS = 15.0
"""Offline zero-phase Butterworth cutoff, in multiples of f (Sec. III.A)."""
BUTTERWORTH_ORDER = 4
KINEMATIC_CUTOFF_BEATS = 40.0
"""Encoder angles are smoothed by the same zero-phase Butterworth response at 40 f before
being differentiated: well above the 15 f of the force channels, so the inertial loads keep
the content that the force filter passes, but it stops the double differentiation of encoder
quantisation steps."""

MEASURABLE_DELTA_T_MAX = 3000.0
"""The sharpest Eq. 18 flip the measurement chain is validated for: the paper's fastest (Exp. 3's
delta_T = 3000). Sharper, the forcing is nearly a square wave and the reference's angular
acceleration jumps at each flip; the jump falls between samples of the F/T sensor and the
encoders, and the Newton-Euler subtraction leaves an aliased residual. Through a perfect lab
tests/test_sensor.py holds measured/model F_v/D within 0.5 % here and finds it off by more than 3 %
at 1e5 (docs/background/measurement-chain.md)."""


# ---------------------------------------------------------------- instrument (hardware model)
def quantise(x, step):
    """Round ``x`` to the nearest multiple of ``step`` (same units)."""
    return step * np.round(np.asarray(x) / step)


def encoder_reading(theta, resolution=ENCODER_RESOLUTION):
    """(n, ...) rad -> quantised encoder angles, rad."""
    return quantise(theta, resolution)


def ft_sensor_reading(force, torque, rng, force_noise=FORCE_NOISE, torque_noise=TORQUE_NOISE,
                      force_resolution=FORCE_RESOLUTION, torque_resolution=TORQUE_RESOLUTION):
    """Exact site-frame readings (n, 3) N and (n, 3) N m -> noisy, quantised (n, 6) [F, M].

    ``rng`` is a numpy Generator: the same seed gives the same noise."""
    f = quantise(np.asarray(force) + force_noise * rng.standard_normal(np.shape(force)), force_resolution)
    m = quantise(np.asarray(torque) + torque_noise * rng.standard_normal(np.shape(torque)), torque_resolution)
    return np.concatenate([f, m], axis=1)


SKIP_CHUNK = 1 << 20
"""Normal draws discarded per call while skipping (bounds the memory of a skip)."""


def _skip_normals(rng, count: int) -> None:
    """Advance ``rng`` past ``count`` standard-normal draws (a Generator's stream does not
    depend on how the draws are split into calls)."""
    while count > 0:
        k = min(count, SKIP_CHUNK)
        rng.standard_normal(k)
        count -= k


def ft_sensor_reading_tail(force, torque, rng, skip: int, **kw):
    """``ft_sensor_reading`` of a record of ``skip`` + n samples, sliced to its last n, given
    only those last n readings (n, 3): the same noise, sample for sample, without holding the
    ``skip`` unrecorded samples (a run's settling beats)."""
    # ft_sensor_reading draws all force noise (row-major), then all torque noise.
    _skip_normals(rng, 3 * skip)
    fn = rng.standard_normal(np.shape(force))
    _skip_normals(rng, 3 * skip)
    tn = rng.standard_normal(np.shape(torque))
    f = quantise(np.asarray(force) + kw.get("force_noise", FORCE_NOISE) * fn,
                 kw.get("force_resolution", FORCE_RESOLUTION))
    m = quantise(np.asarray(torque) + kw.get("torque_noise", TORQUE_NOISE) * tn,
                 kw.get("torque_resolution", TORQUE_RESOLUTION))
    return np.concatenate([f, m], axis=1)


# ---------------------------------------------------------------- periodic filters
def butterworth_gain2(freq_hz, cutoff_hz, order=BUTTERWORTH_ORDER):
    """|H|^2 of a Butterworth low-pass: the magnitude response of a zero-phase (forward-backward) pass."""
    return 1.0 / (1.0 + (np.asarray(freq_hz) / cutoff_hz) ** (2 * order))


def periodic_derivatives(x, dt, cutoff_hz=None, order=BUTTERWORTH_ORDER):
    """Smoothed value, first and second derivative of a periodic record (whole periods).

    Spectral: X(w) |H(w)|^2 (i w)^k, with |H|^2 the zero-phase Butterworth response (none if
    ``cutoff_hz`` is None). x: (n, ...) along axis 0, sampled every ``dt`` s.
    Returns three arrays shaped like x: units of x, per s, per s^2."""
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    X = np.fft.rfft(x, axis=0)
    freq = np.fft.rfftfreq(n, dt)
    shape = (-1,) + (1,) * (x.ndim - 1)
    if cutoff_hz is not None:
        X = X * butterworth_gain2(freq, cutoff_hz, order).reshape(shape)
    iw = (2j * math.pi * freq).reshape(shape)
    if n % 2 == 0:
        # The Nyquist bin's derivative is not real-valued: drop it.
        iw[-1] = 0.0
    return (np.fft.irfft(X, n, axis=0), np.fft.irfft(iw * X, n, axis=0),
            np.fft.irfft(iw * iw * X, n, axis=0))


def first_order_lowpass(x, dt, cutoff_hz, samples_per_cycle):
    """Causal first-order low-pass (bilinear), the lab's online filter, on a periodic record:
    warmed up on the record's last beat. x: (n, ...) along axis 0."""
    sos = iir.butter_lowpass_sos(1, cutoff_hz, 1.0 / dt)
    x = np.asarray(x, dtype=float)
    N = int(samples_per_cycle)
    y = iir.sosfilt(sos, np.concatenate([x[-N:], x], axis=0))
    return y[N:]


def zero_phase_lowpass(x, dt, cutoff_hz, samples_per_cycle, order=BUTTERWORTH_ORDER):
    """Zero-phase Butterworth low-pass (forward-backward, ``iir.sosfiltfilt``) over a periodic record, padded by
    one beat of its own continuation on each side. x: (n, ...) along axis 0."""
    sos = iir.butter_lowpass_sos(order, cutoff_hz, 1.0 / dt)
    x = np.asarray(x, dtype=float)
    N = int(samples_per_cycle)
    padded = np.concatenate([x[-N:], x, x[:N]], axis=0)
    return iir.sosfiltfilt(sos, padded)[N:-N]


def beat_average(x, samples_per_cycle):
    """(n, ...) whole beats -> (N, ...) the ensemble-averaged beat."""
    x = np.asarray(x)
    N = int(samples_per_cycle)
    beats = x.shape[0] // N
    return x[: beats * N].reshape((beats, N) + x.shape[1:]).mean(axis=0)


# ---------------------------------------------------------------- kinematics from encoders
def encoder_motion(theta_f, theta_r, dt, f, beta, cutoff_beats=KINEMATIC_CUTOFF_BEATS):
    """WingMotion from encoder angles (n,) rad over whole beats: smoothed and differentiated
    spectrally (see KINEMATIC_CUTOFF_BEATS)."""
    cut = cutoff_beats * f if cutoff_beats else None
    thf = periodic_derivatives(theta_f, dt, cut)
    thr = periodic_derivatives(theta_r, dt, cut)
    t = np.arange(np.size(theta_f)) * dt
    return WingMotion(t=t, theta_f=thf[0], dtheta_f=thf[1], ddtheta_f=thf[2], theta_r=thr[0],
                      dtheta_r=thr[1], ddtheta_r=thr[2], f=float(f), beta=float(beta))


# ---------------------------------------------------------------- Newton-Euler subtraction
def gravity_inertial_wrench(motion: WingMotion, mass: MassProperties, site_pos, site_rot,
                            gravity=GRAVITY):
    """(n, 6) [F N, M N m] the mount must apply to the wing at the sensor site when no air acts,
    site frame, moment about the site: Newton-Euler for the rigid wing about the fixed base B.

    site_pos: (3,) m and site_rot: (3, 3) site-to-wing rotation, the sensor's mounting."""
    w = wing_angular_velocity(motion.theta_r, motion.dtheta_f, motion.dtheta_r)
    dw = wing_angular_acceleration(motion.theta_r, motion.dtheta_f, motion.dtheta_r,
                                   motion.ddtheta_f, motion.ddtheta_r)
    c = mass.com
    a_com = np.cross(dw, c) + np.cross(w, np.cross(w, c))
    R_ow = wing_to_world(motion.beta, motion.theta_f, motion.theta_r)
    g_wing = np.einsum("nji,j->ni", R_ow, np.array([0.0, 0.0, -gravity]))
    force = mass.mass * (a_com - g_wing)
    I = mass.inertia
    torque_com = dw @ I.T + np.cross(w, w @ I.T)
    torque_site = torque_com + np.cross(c - np.asarray(site_pos), force)
    R = np.asarray(site_rot)
    return np.concatenate([force @ R, torque_site @ R], axis=1)


def site_to_wing(wrench_site, site_pos, site_rot) -> WingWrench:
    """(n, 6) site-frame wrench, moment about the site -> WingWrench in the wing frame about B."""
    R = np.asarray(site_rot)
    F = wrench_site[:, :3] @ R.T
    M = wrench_site[:, 3:] @ R.T + np.cross(np.asarray(site_pos), F)
    return WingWrench(force=F, moment=M)


def measured_aero_wrench(sensor, motion: WingMotion, mass: MassProperties, site_pos, site_rot,
                         dt, samples_per_cycle, online_cutoff_hz=ONLINE_CUTOFF_HZ,
                         offline_cutoff_beats=OFFLINE_CUTOFF_BEATS) -> WingWrench:
    """The whole pipeline: raw sensor (n, 6) site frame over whole beats -> aerodynamic wrench
    on the wing (wing frame, about B), filtered as the lab filtered it.

    The sensor reads what the mount applies to the wing; without air that is the gravity and
    inertial wrench, so the air's share is (gravity + inertial) - reading."""
    aero_site = gravity_inertial_wrench(motion, mass, site_pos, site_rot) - np.asarray(sensor)
    online = first_order_lowpass(aero_site, dt, online_cutoff_hz, samples_per_cycle)
    offline = zero_phase_lowpass(online, dt, offline_cutoff_beats * motion.f, samples_per_cycle)
    return site_to_wing(offline, site_pos, site_rot)
