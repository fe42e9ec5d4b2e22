#!/usr/bin/env python3
"""Independent reference implementation (test oracle) of the Zhao 2026 model
as specified in docs/model.md.

Written from docs/model.md (and the output names / sign conventions of
include/gp_zhao.h) alone: no file of core/ or tests/unit/ was read.  Pure
Python 3 standard library.

The joint moments are NOT computed by a Newton-Euler recursion.  They come
from the Lagrangian form of docs/model.md section 6: the generalised forces
Q = M(q) q'' + (velocity terms) + (gravity terms) are evaluated from explicit
closed-form expressions of the mass matrix of the 6-coordinate system
q = (x_h, y_h, th_thigh_L, th_shank_L, th_thigh_R, th_shank_R), and the joint
moments are solved from the virtual-work expressions of the Q's with the
ground-couple closure C_i = w_i * sum(C).  The explicit Q formulas are
checked in --selfcheck against a purely numerical Lagrangian (central
differences of L(q, q')), and the whole solution against whole-body linear
and angular momentum balance.

Three variants (docs/model.md section 9): pendulum and literal (stance leg a
rigid rod, R = 0) and rollover (stance limb rolling on an arc of radius
R = 0.17 H, ground force at the centre of pressure carried to the shank's
end by a massless foot, M_ankle = C + (r_cop - r_end) x F, stance knee bent).
The same Lagrangian/virtual-work solve serves all three; rollover only
changes the hip placement, the stance shank angle and the point of action.

Usage:
    python3 tests/golden/zhao_golden.py > tests/golden/zhao_reference.csv
    python3 tests/golden/zhao_golden.py --selfcheck        (checks, to stderr)
    python3 tests/golden/zhao_golden.py --explain pendulum 30   (or literal, rollover)
    python3 tests/golden/zhao_golden.py --static           (hand-check postures)
"""

import math
import random
import sys
from fractions import Fraction

# ---------------------------------------------------------------------------
# Reference subject and options (brief; docs/model.md section 1)
# ---------------------------------------------------------------------------
LEG_LENGTH_M = 0.89
BODY_MASS_KG = 74.3
CADENCE_STEPS_PER_MIN = 112.852664576803
CADENCE_STRIDES_PER_S = CADENCE_STEPS_PER_MIN / 120.0   # section 1: steps/min / 120
DOUBLE_SUPPORT = 0.12
SAMPLES = 101

# Standard gravity.  docs/model.md never states g; the brief's standing check
# (GRF_y = 74.3 * 9.80665) fixes it.  (Ambiguity A1 in README.md.)
G = 9.80665

# ---------------------------------------------------------------------------
# Section 3 / Table 1: Fourier coefficients (B in rad/m, phases in rad)
# ---------------------------------------------------------------------------
HIP_B = (0.086, -0.316, -0.067, 0.026)
HIP_PHI = (-1.105, 1.433, 0.187)
KNEE_B = (0.468, 0.465, 0.311, -0.093)
# Section 3 and section 7 point 2: the knee phases get + (pi, 2 pi, 3 pi).
KNEE_PHI = (0.244 + math.pi, -0.990 + 2.0 * math.pi, 0.266 + 3.0 * math.pi)

# include/gp_zhao.h GP_ZHAO_ROLLOVER_RADIUS_PER_STATURE; docs/model.md section 4:
# roll-over arc radius R = 0.17 H (Hansen & Meier 2010).  R = 0 is the rod.
ROLLOVER_RADIUS_PER_STATURE = 0.17

VARIANTS = ("pendulum", "literal", "rollover")   # CSV order (old rows first)

LEFT, RIGHT = 0, 1
SIDE_NAME = ("left", "right")


# ---------------------------------------------------------------------------
# Section 2: body segments (Winter Fig. 4.1 / Table 4.1)
# ---------------------------------------------------------------------------
class Body:
    def __init__(self, leg_length, mass):
        self.M = mass
        self.H = leg_length / (0.245 + 0.246)          # stature H = l / 0.491
        self.lt = 0.245 * self.H                         # thigh: hip to knee
        self.leg = 0.246 * self.H                        # knee to malleolus
        self.ls = (0.246 + 0.039) * self.H               # shank link: knee to floor
        self.L = self.lt + self.ls                       # stance rod = 0.530 H
        self.mt = 0.100 * mass                           # thigh mass
        self.ct = 0.433 * self.lt                        # thigh COM from hip
        self.It = self.mt * (0.323 * self.lt) ** 2       # about COM (radius of gyration)
        self.ms = 0.061 * mass                           # shank = leg + foot
        self.cs = 0.606 * self.leg                       # shank COM from knee
        self.Is = self.ms * (0.416 * self.leg) ** 2      # about COM
        self.m = mass - 2.0 * (self.mt + self.ms)        # HAT point mass = 0.678 M
        # Combinations that appear in the mass matrix (derived below).
        self.Kt = self.mt * self.ct + self.ms * self.lt  # first moment of the leg about the hip, thigh part
        self.Ks = self.ms * self.cs                      # first moment of the shank about the knee
        self.Jt = self.mt * self.ct ** 2 + self.It + self.ms * self.lt ** 2
        self.Js = self.ms * self.cs ** 2 + self.Is
        self.Jts = self.ms * self.lt * self.cs
        self.R = ROLLOVER_RADIUS_PER_STATURE * self.H    # roll-over arc radius (rollover only)

    def radius(self, variant):
        """Section 4: the rod variants are R = 0."""
        return self.R if variant == "rollover" else 0.0


# ---------------------------------------------------------------------------
# Section 3, eq. 1-2: joint angles with exact derivatives
# ---------------------------------------------------------------------------
def fourier(B, phi, l, f, t, side):
    """phi(t) = l (B0 + sum_j Bj sin(2 pi j f t + phi_j [+ j pi on the right]))
    and its exact first and second time derivatives."""
    v, r, a = l * B[0], 0.0, 0.0
    for j in (1, 2, 3):
        w = 2.0 * math.pi * j * f
        arg = w * t + phi[j - 1] + (j * math.pi if side == RIGHT else 0.0)
        amp = l * B[j]
        v += amp * math.sin(arg)
        r += amp * w * math.cos(arg)
        a -= amp * w * w * math.sin(arg)
    return (v, r, a)


def joint_angles(l, f, t, side):
    return (fourier(HIP_B, HIP_PHI, l, f, t, side),
            fourier(KNEE_B, KNEE_PHI, l, f, t, side))


# ---------------------------------------------------------------------------
# Frame helpers (section 2): e(th) = (sin th, -cos th), e'(th) = (cos th, sin th)
# ---------------------------------------------------------------------------
def e(th):
    return (math.sin(th), -math.cos(th))


def ep(th):
    return (math.cos(th), math.sin(th))


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1]


def cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


# ---------------------------------------------------------------------------
# Section 4: phases
# ---------------------------------------------------------------------------
def leg_phase(u, d):
    """u, d exact Fractions, 0 <= u < 1.  A sample on a boundary belongs to
    the later phase (section 4)."""
    if u < d:
        return "lead"      # leading double support
    if u < Fraction(1, 2):
        return "single"    # single stance
    if u < Fraction(1, 2) + d:
        return "trail"     # trailing double support
    return "swing"


def rod_hip(L, phi, R=0.0, phi0=None):
    """Section 4, single support: hip placed by a limb at thigh angle phi that
    rolls without slipping on an arc of radius R whose centre lies on the
    thigh's axis L - R from the hip; first contact at the origin, at angle
    phi0.  R = 0 is the rigid rod pinned at the origin (phi0 then irrelevant).
        x = -R (phi - phi0) - (L - R) sin phi,   y = R + (L - R) cos phi
    Returns (pos, vel, acc), each (x, y).  For R = 0 every expression below
    reduces bit for bit to the rod's (-L sin, L cos, ...), so the pendulum and
    literal rows are unchanged."""
    p, pd, pdd = phi
    if phi0 is None:
        phi0 = p
    s, c = math.sin(p), math.cos(p)
    Lr = L - R                                   # hip to arc centre
    pos = (-R * (p - phi0) - Lr * s, R + Lr * c)
    vel = (-R * pd - Lr * c * pd, -Lr * s * pd)
    acc = (-R * pdd - Lr * (c * pdd - s * pd * pd), -Lr * (s * pdd + c * pd * pd))
    return pos, vel, acc


def quintic(tau):
    """Section 4: s = 10 tau^3 - 15 tau^4 + 6 tau^5 and its tau-derivatives."""
    s = 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5
    s1 = 30 * tau ** 2 - 60 * tau ** 3 + 30 * tau ** 4
    s2 = 60 * tau - 180 * tau ** 2 + 120 * tau ** 3
    return s, s1, s2


# ---------------------------------------------------------------------------
# The kinematic state at one instant (sections 3-4)
# ---------------------------------------------------------------------------
class State:
    pass


def state_at(body, l, f, d, c_frac, t=None, variant="pendulum"):
    """c_frac: exact Fraction of the cycle (0..1).  t defaults to c/f.
    variant selects the hip placement (R) and whether a leg on the ground
    is a rod (pendulum, literal) or keeps its knee bent (rollover)."""
    st = State()
    R = body.radius(variant)
    bent = (variant == "rollover")
    st.variant, st.R = variant, R
    c = float(c_frac)
    if t is None:
        t = c / f
    st.c, st.t = c, t
    d_frac = Fraction(str(d))
    st.u = [c_frac % 1, (c_frac + Fraction(1, 2)) % 1]    # left u = c, right u = c + 1/2 (mod 1)
    st.phase = [leg_phase(st.u[s], d_frac) for s in (LEFT, RIGHT)]
    st.hip, st.knee, st.th_t, st.th_s = [None, None], [None, None], [None, None], [None, None]
    for s in (LEFT, RIGHT):
        hip, knee = joint_angles(l, f, t, s)
        st.hip[s], st.knee[s] = hip, knee
        st.th_t[s] = hip                                   # Zhao 2.6: thigh at phi_hip
        if st.phase[s] == "swing" or bent:                 # two-link leg (swing; rollover stance)
            st.th_s[s] = tuple(hip[k] - knee[k] for k in range(3))
        else:                                              # rod variants, leg on the ground: rigid rod
            st.th_s[s] = hip
    st.ground = [st.phase[s] != "swing" for s in (LEFT, RIGHT)]

    if "swing" in st.phase:
        # Single support: the stance leg's rod places the hip.
        S = LEFT if st.phase[LEFT] == "single" else RIGHT
        assert st.phase[S] == "single"
        st.w = [0.0, 0.0]
        st.w[S] = 1.0
        st.leading = None
        # First contact at the origin at the stance leg's heel strike.
        hipS_hs, _ = joint_angles(l, f, t - float(st.u[S]) / f, S)
        st.hip_pos, st.hip_vel, st.hip_acc = rod_hip(body.L, st.hip[S], R, hipS_hs[0])
        st.tau = None
    else:
        # Double support, leading A, trailing B, tau = u_A / d.
        A = LEFT if st.phase[LEFT] == "lead" else RIGHT
        B = 1 - A
        assert st.phase[A] == "lead" and st.phase[B] == "trail"
        tau = float(st.u[A] / d_frac)
        st.tau, st.leading = tau, A
        st.w = [0.0, 0.0]
        st.w[A], st.w[B] = tau, 1.0 - tau                  # section 4, load share
        # Leading heel strike time: where u_A was 0.
        t_hs = t - float(st.u[A]) / f
        hipA_hs, _ = joint_angles(l, f, t_hs, A)
        hipB_hs, _ = joint_angles(l, f, t_hs, B)
        # Each limb's placement in a frame whose origin is its first contact
        # and whose phi0 is its angle at t_hs.  For the trailing limb B that
        # is not its own heel strike but only translates the whole frame in
        # x, which no output depends on (positions enter only relative to
        # the hip, and through D = h_A - h_B).  The leading foot landed where
        # its limb met the floor at t_hs, so that h_A(t_hs).x = h_B(t_hs).x:
        #   xA - (L - R) sin phi_A(t_hs) = -(L - R) sin phi_B(t_hs).
        # For R = 0 this is the earlier x_A = L (sin phi_A - sin phi_B).
        xA = (body.L - R) * (math.sin(hipA_hs[0]) - math.sin(hipB_hs[0]))
        pB, vB, aB = rod_hip(body.L, st.hip[B], R, hipB_hs[0])   # trailing frame
        pA, vA, aA = rod_hip(body.L, st.hip[A], R, hipA_hs[0])
        pA = (pA[0] + xA, pA[1])                           # leading foot's first contact at x = xA
        s0, s1, s2 = quintic(tau)
        T = 1.0 / f
        sd = s1 / (d * T)                                  # s' / (dT)
        sdd = s2 / (d * T) ** 2                            # s'' / (dT)^2
        D = [pA[k] - pB[k] for k in range(2)]
        Dd = [vA[k] - vB[k] for k in range(2)]
        Ddd = [aA[k] - aB[k] for k in range(2)]
        st.hip_pos = tuple(pB[k] + s0 * D[k] for k in range(2))
        st.hip_vel = tuple(vB[k] + sd * D[k] + s0 * Dd[k] for k in range(2))
        st.hip_acc = tuple(aB[k] + sdd * D[k] + 2 * sd * Dd[k] + s0 * Ddd[k] for k in range(2))
        st.xA, st.s = xA, (s0, sd, sdd)
    return st


# ---------------------------------------------------------------------------
# Lagrangian generalised forces (section 6, eq. 11-13), explicit form.
#
# One leg hanging from the hip h with thigh angle a and shank angle b:
#   r_thigh = h + ct e(a),   r_shank = h + lt e(a) + cs e(b)
#   T_leg = 1/2 (mt+ms)|h'|^2 + Kt h'.e'(a) a' + Ks h'.e'(b) b'
#         + 1/2 Jt a'^2 + Jts cos(a-b) a' b' + 1/2 Js b'^2
#   V_leg = g[(mt+ms) y_h - Kt cos a - Ks cos b]
# with Kt = mt ct + ms lt, Ks = ms cs, Jt = mt ct^2 + It + ms lt^2,
# Js = ms cs^2 + Is, Jts = ms lt cs.  The HAT adds 1/2 m |h'|^2 and m g y_h.
# Lagrange's equations d/dt dL/dq' - dL/dq = Q give, per leg,
#   Q_a = Kt (cos a xh'' + sin a yh'') + Jt a'' + Jts [cos(a-b) b'' + sin(a-b) b'^2] + Kt g sin a
#   Q_b = Ks (cos b xh'' + sin b yh'') + Js b'' + Jts [cos(a-b) a'' - sin(a-b) a'^2] + Ks g sin b
# and for the hip coordinates (summed over legs, plus HAT)
#   Q_x = M xh'' + sum Kt (cos a a'' - sin a a'^2) + Ks (cos b b'' - sin b b'^2)
#   Q_y = M yh'' + sum Kt (sin a a'' + cos a a'^2) + Ks (sin b b'' + cos b b'^2) + M g
# ---------------------------------------------------------------------------
def leg_hip_terms(body, a, b):
    """Leg's contribution to Q_x, Q_y other than (mt+ms) h'' and gravity:
    the leg's momentum rate relative to the hip."""
    (A, Ad, Add), (Bv, Bd, Bdd) = a, b
    rx = body.Kt * (math.cos(A) * Add - math.sin(A) * Ad * Ad) + \
        body.Ks * (math.cos(Bv) * Bdd - math.sin(Bv) * Bd * Bd)
    ry = body.Kt * (math.sin(A) * Add + math.cos(A) * Ad * Ad) + \
        body.Ks * (math.sin(Bv) * Bdd + math.cos(Bv) * Bd * Bd)
    return rx, ry


def leg_angle_Q(body, hacc, a, b):
    (A, Ad, Add), (Bv, Bd, Bdd) = a, b
    xdd, ydd = hacc
    Qa = body.Kt * (math.cos(A) * xdd + math.sin(A) * ydd) + body.Jt * Add + \
        body.Jts * (math.cos(A - Bv) * Bdd + math.sin(A - Bv) * Bd * Bd) + body.Kt * G * math.sin(A)
    Qb = body.Ks * (math.cos(Bv) * xdd + math.sin(Bv) * ydd) + body.Js * Bdd + \
        body.Jts * (math.cos(A - Bv) * Add - math.sin(A - Bv) * Ad * Ad) + body.Ks * G * math.sin(Bv)
    return Qa, Qb


def Q_hip(body, hacc, st):
    qx, qy = body.M * hacc[0], body.M * (hacc[1] + G)
    for s in (LEFT, RIGHT):
        rx, ry = leg_hip_terms(body, st.th_t[s], st.th_s[s])
        qx += rx
        qy += ry
    return qx, qy


# ---------------------------------------------------------------------------
# Sections 5-6: GRF and joint moments of one state
# ---------------------------------------------------------------------------
def dynamics(body, variant, st):
    out = {}
    hacc = st.hip_acc
    # eq. 5-8: F_tot = sum_b m_b (a_b + g y) = (Q_x, Q_y) with the rod hip.
    Ftot = Q_hip(body, hacc, st)
    rel = [leg_hip_terms(body, st.th_t[s], st.th_s[s]) for s in (LEFT, RIGHT)]
    mleg = body.mt + body.ms
    F = [(0.0, 0.0), (0.0, 0.0)]
    cop = [None, None]       # where each foot's force acts, relative to the hip
    if variant == "literal":
        if st.tau is None:                     # single support: eq. 5-6
            S = LEFT if st.w[LEFT] == 1.0 else RIGHT
            F[S] = Ftot
        else:                                  # double support: eq. 9, eq. 10 corrected
            A, tau = st.leading, st.tau
            B = 1 - A
            # leg momentum rates m_leg a_leg (absolute) of each leg
            pa = [(mleg * hacc[0] + rel[s][0], mleg * hacc[1] + rel[s][1]) for s in (LEFT, RIGHT)]
            FyB = body.M * G * (1 - tau) + body.m * hacc[1] / 2 + pa[B][1]
            FyA = body.M * G * tau + body.m * hacc[1] / 2 + pa[A][1]
            FxB = (1 - tau) * body.m * hacc[0] / 2 + pa[B][0]
            FxA = (1 + tau) * body.m * hacc[0] / 2 + pa[A][0]
            F[A], F[B] = (FxA, FyA), (FxB, FyB)
    elif variant == "pendulum":
        # Section 5, pendulum: F_y,i = w_i F_y,tot; F_x,i = -F_y,i tan(phi_i),
        # phi_i the rod (= thigh, locked) angle of foot i.
        for s in (LEFT, RIGHT):
            if st.ground[s] and st.w[s] != 0.0:
                Fy = st.w[s] * Ftot[1]
                F[s] = (-Fy * math.tan(st.th_t[s][0]), Fy)
            elif st.ground[s]:
                F[s] = (0.0, 0.0)
        # HAT's x'' chosen so that sum m_b a_b,x = sum F_x, the legs keeping
        # their motion relative to the hip.
        sumFx = F[0][0] + F[1][0]
        xdd = (sumFx - rel[0][0] - rel[1][0]) / body.M
        hacc = (xdd, hacc[1])
        Ftot = Q_hip(body, hacc, st)
    elif variant == "rollover":
        # Section 5, rollover: as pendulum (F_y,i = w_i F_y,tot), but foot i's
        # force acts at its centre of pressure on the floor under its arc's
        # centre, x_i = x_h + (L - R) sin phi_i, y_i = 0, and points at the
        # hip: F_x,i = F_y,i (x_h - x_i) / y_h = -F_y,i (L - R) sin phi_i / y_h.
        # phi_i is the thigh's angle (the arc centre is on the thigh's axis),
        # y_h the hip height used (blended in double support; floor y = 0).
        yh = st.hip_pos[1]
        for s in (LEFT, RIGHT):
            if st.ground[s]:
                dx = (body.L - st.R) * math.sin(st.th_t[s][0])     # x_i - x_h
                cop[s] = (dx, -yh)                                  # r_cop - r_hip
                if st.w[s] != 0.0:
                    Fy = st.w[s] * Ftot[1]
                    F[s] = (Fy * (-dx) / yh, Fy)
        # Horizontal hip acceleration from Newton, legs keeping their motion
        # relative to the hip (as pendulum; README ambiguity 6 / R8).
        sumFx = F[0][0] + F[1][0]
        xdd = (sumFx - rel[0][0] - rel[1][0]) / body.M
        hacc = (xdd, hacc[1])
        Ftot = Q_hip(body, hacc, st)
    else:
        raise ValueError(variant)

    # Section 6: Q_thigh,i = M_hip,i - M_knee,i + lt e'(th_t).F_i,
    #            Q_shank,i = M_knee,i + M_ankle,i + ls e'(th_s).F_i,
    # M_ankle,i = C_i + (r_cop - r_end) x F_i (massless foot; the lever is 0
    # in the rod variants, where the force acts at the shank's end).
    M0hip, M0knee, Qs, lever, rend = [0, 0], [0, 0], [0, 0], [0.0, 0.0], [None, None]
    for s in (LEFT, RIGHT):
        Qa, Qb = leg_angle_Q(body, hacc, st.th_t[s], st.th_s[s])
        Qs[s] = (Qa, Qb)
        gt = body.lt * dot(ep(st.th_t[s][0]), F[s])
        gs = body.ls * dot(ep(st.th_s[s][0]), F[s])
        if cop[s] is not None:
            et, es = e(st.th_t[s][0]), e(st.th_s[s][0])
            rend[s] = (body.lt * et[0] + body.ls * es[0], body.lt * et[1] + body.ls * es[1])
            lever[s] = cross((cop[s][0] - rend[s][0], cop[s][1] - rend[s][1]), F[s])
        M0knee[s] = Qb - gs - lever[s]         # knee moment with no couple
        M0hip[s] = Qa - gt + M0knee[s]         # hip moment with no couple
    # Closure: HAT has no rotational inertia -> M_hip,L + M_hip,R = 0;
    # M_hip,i = M0hip,i - C_i  ->  sum C = sum M0hip;  C_i = w_i sum C.
    sumC = M0hip[0] + M0hip[1]
    C = [st.w[s] * sumC for s in (LEFT, RIGHT)]
    Mhip = [M0hip[s] - C[s] for s in (LEFT, RIGHT)]
    Mknee = [M0knee[s] - C[s] for s in (LEFT, RIGHT)]
    Mankle = [C[s] + lever[s] for s in (LEFT, RIGHT)]
    if variant == "literal":
        # eq. 16 as printed, z-moments, for every leg on the ground.
        for s in (LEFT, RIGHT):
            if st.ground[s]:
                Mknee[s] = C[s] * body.ls / body.L + Mhip[s] * body.lt / body.L
    out.update(F=F, Ftot=Ftot, hacc=hacc, Q=Qs, Qhip=Q_hip(body, hacc, st),
               M0hip=M0hip, M0knee=M0knee, C=C, Mhip=Mhip, Mknee=Mknee,
               cop=cop, rend=rend, lever=lever, Mankle=Mankle,
               hip_ext=[-Mhip[s] for s in (0, 1)],
               knee_ext=[Mknee[s] for s in (0, 1)],
               ankle_pf=[Mankle[s] for s in (0, 1)])
    return out


# ---------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------
SERIES = ("hip_flexion_rad", "knee_flexion_rad", "hip_extensor_moment_Nm",
          "knee_extensor_moment_Nm", "ankle_plantarflexor_moment_Nm",
          "grf_vertical_N", "grf_anterior_N")


def fmt(x):
    if x == 0.0:
        x = 0.0   # no "-0"
    return "%.17g" % x


def rows():
    body = Body(LEG_LENGTH_M, BODY_MASS_KG)
    f = CADENCE_STRIDES_PER_S
    for variant in VARIANTS:
        for i in range(SAMPLES):
            st = state_at(body, LEG_LENGTH_M, f, DOUBLE_SUPPORT, Fraction(i, SAMPLES - 1),
                          variant=variant)
            o = dynamics(body, variant, st)
            vals = []
            for s in (LEFT, RIGHT):
                vals += [st.hip[s][0], st.knee[s][0], o["hip_ext"][s], o["knee_ext"][s],
                         o["ankle_pf"][s], o["F"][s][1], o["F"][s][0]]
            yield variant, i, vals


def write_csv(out):
    w = out.write
    w("# Zhao 2026 gait model: golden reference values\n")
    w("# generated by tests/golden/zhao_golden.py from docs/model.md (independent of core/)\n")
    w("# inputs: leg length %r m, body mass %r kg, cadence %r steps/min = %r strides/s,\n"
      % (LEG_LENGTH_M, BODY_MASS_KG, CADENCE_STEPS_PER_MIN, CADENCE_STRIDES_PER_S))
    w("#   double support %r of the cycle, %d samples (sample i at fraction i/%d, t = (i/%d)/f),\n"
      % (DOUBLE_SUPPORT, SAMPLES, SAMPLES - 1, SAMPLES - 1))
    w("#   g = %r m/s^2; variants pendulum, literal and rollover (R = %r H)\n"
      % (G, ROLLOVER_RADIUS_PER_STATURE))
    w("# units: angles rad (flexion +); moments N*m (internal; hip extensor, knee extensor,\n")
    w("#   ankle plantarflexor +); GRF N (vertical up +, anterior forward +)\n")
    w("# see tests/golden/README.md for the spec ambiguities and how they were resolved\n")
    head = ["variant", "sample"] + ["%s_%s" % (SIDE_NAME[s], n) for s in (0, 1) for n in SERIES]
    w(",".join(head) + "\n")
    for variant, i, vals in rows():
        w(",".join([variant, str(i)] + [fmt(v) for v in vals]) + "\n")


# ---------------------------------------------------------------------------
# Self-checks (stderr).  None of them feeds the output.
# ---------------------------------------------------------------------------
def lagrangian(body, q, qd):
    """L = sum(1/2 m v^2 + 1/2 I w^2) - sum m g y, written from positions only."""
    xh, yh = q[0], q[1]
    T, V = 0.5 * body.m * (qd[0] ** 2 + qd[1] ** 2), body.m * G * yh
    for k in (2, 4):
        a, b, ad, bd = q[k], q[k + 1], qd[k], qd[k + 1]
        # thigh COM position/velocity
        xt, yt = xh + body.ct * math.sin(a), yh - body.ct * math.cos(a)
        vxt, vyt = qd[0] + body.ct * math.cos(a) * ad, qd[1] + body.ct * math.sin(a) * ad
        xs = xh + body.lt * math.sin(a) + body.cs * math.sin(b)
        ys = yh - body.lt * math.cos(a) - body.cs * math.cos(b)
        vxs = qd[0] + body.lt * math.cos(a) * ad + body.cs * math.cos(b) * bd
        vys = qd[1] + body.lt * math.sin(a) * ad + body.cs * math.sin(b) * bd
        T += 0.5 * body.mt * (vxt ** 2 + vyt ** 2) + 0.5 * body.It * ad ** 2
        T += 0.5 * body.ms * (vxs ** 2 + vys ** 2) + 0.5 * body.Is * bd ** 2
        V += body.mt * G * yt + body.ms * G * ys
    return T - V


def numeric_Q(body, q, qd, qdd, h=1e-4):
    """d/dt dL/dq' - dL/dq by central differences."""
    n = 6

    def dL_dqd(qq, vv, k):
        vp, vm = list(vv), list(vv)
        vp[k] += h
        vm[k] -= h
        return (lagrangian(body, qq, vp) - lagrangian(body, qq, vm)) / (2 * h)

    Q = []
    for k in range(n):
        # d/dt (dL/dq'_k) = sum_j d2L/dq'_k dq_j q'_j + d2L/dq'_k dq'_j q''_j
        dt = 0.0
        for j in range(n):
            qp, qm = list(q), list(q)
            qp[j] += h
            qm[j] -= h
            dt += (dL_dqd(qp, qd, k) - dL_dqd(qm, qd, k)) / (2 * h) * qd[j]
            vp, vm = list(qd), list(qd)
            vp[j] += h
            vm[j] -= h
            dt += (dL_dqd(q, vp, k) - dL_dqd(q, vm, k)) / (2 * h) * qdd[j]
        qp, qm = list(q), list(q)
        qp[k] += h
        qm[k] -= h
        dLdq = (lagrangian(body, qp, qd) - lagrangian(body, qm, qd)) / (2 * h)
        Q.append(dt - dLdq)
    return Q


def rollover_checks(body, st, o, note, i):
    """Per-sample checks of the rollover solution that do not feed the output:
    the force line through the hip, the load share, and each segment's own
    Newton-Euler balance (a check of the Lagrangian Q's and of the solved
    moments, not the method: the moments come from dynamics())."""
    F, hacc = o["F"], o["hacc"]
    for s in (0, 1):
        if not st.ground[s]:
            note("rollover: swing foot force/ankle (N, N*m)",
                 max(abs(F[s][0]), abs(F[s][1]), abs(o["Mankle"][s])))
            continue
        cop = o["cop"][s]
        note("rollover: COP on the floor, y_cop + y_h (m)", cop[1] + st.hip_pos[1])
        # force line from the COP through the hip: (0 - cop) x F = 0
        note("rollover: force line misses hip (N*m)", cross((-cop[0], -cop[1]), F[s]))
        note("rollover: F_y,i - w_i F_y,tot (N)", F[s][1] - st.w[s] * o["Ftot"][1])
    for s in (0, 1):
        (a, ad, add), (b, bd, bdd) = st.th_t[s], st.th_s[s]
        et, es, ept, eps_ = e(a), e(b), ep(a), ep(b)
        # shank COM acceleration, knee position (relative to the hip)
        knee = (body.lt * et[0], body.lt * et[1])
        rs = (knee[0] + body.cs * es[0], knee[1] + body.cs * es[1])
        ak = tuple(hacc[k] + body.lt * (ept[k] * add - et[k] * ad * ad) for k in range(2))
        as_ = tuple(ak[k] + body.cs * (eps_[k] * bdd - es[k] * bd * bd) for k in range(2))
        at = tuple(hacc[k] + body.ct * (ept[k] * add - et[k] * ad * ad) for k in range(2))
        # shank: force from the thigh at the knee Fk; from the foot F (at the
        # shank's end) and the moment M_ankle; moment from the thigh M_knee.
        Fk = (body.ms * as_[0] - F[s][0], body.ms * (as_[1] + G) - F[s][1])
        rend = (knee[0] + body.ls * es[0], knee[1] + body.ls * es[1])
        lhs = o["Mknee"][s] + o["Mankle"][s] + cross((rend[0] - rs[0], rend[1] - rs[1]), F[s]) \
            + cross((knee[0] - rs[0], knee[1] - rs[1]), Fk)
        note("rollover: shank Euler about its COM (N*m)", lhs - body.Is * bdd)
        # thigh: from the hip (HAT) force Fh, moment M_hip; from the shank
        # -Fk at the knee and -M_knee.
        Fh = (body.mt * at[0] + Fk[0], body.mt * (at[1] + G) + Fk[1])
        rt = (body.ct * et[0], body.ct * et[1])
        lhs = o["Mhip"][s] - o["Mknee"][s] + cross((-rt[0], -rt[1]), Fh) \
            + cross((knee[0] - rt[0], knee[1] - rt[1]), (-Fk[0], -Fk[1]))
        note("rollover: thigh Euler about its COM (N*m)", lhs - body.It * add)


def selfcheck():
    body = Body(LEG_LENGTH_M, BODY_MASS_KG)
    l, f, d = LEG_LENGTH_M, CADENCE_STRIDES_PER_S, DOUBLE_SUPPORT
    worst = {}

    def note(name, err):
        worst[name] = max(worst.get(name, 0.0), abs(err))

    # 1. Fourier derivatives vs finite differences.
    hstep = 1e-5
    for i in range(0, 100):
        t = (i / 100) / f
        for s in (0, 1):
            for B, ph in ((HIP_B, HIP_PHI), (KNEE_B, KNEE_PHI)):
                v = fourier(B, ph, l, f, t, s)
                vp = fourier(B, ph, l, f, t + hstep, s)
                vm = fourier(B, ph, l, f, t - hstep, s)
                note("angle rate (rad/s)", v[1] - (vp[0] - vm[0]) / (2 * hstep))
                note("angle accel (rad/s^2)", v[2] - (vp[0] - 2 * v[0] + vm[0]) / hstep ** 2)
    # 2. Hip path derivatives vs finite differences (within a phase), for
    #    the rod (R = 0) and the roll-over arc (R = 0.17 H).
    T = 1 / f
    for pv, tag in (("pendulum", "rod"), ("rollover", "arc")):
        for i in range(1, 100):
            for off in (0.3e-2, 0.7e-2):
                cf = Fraction(i, 100) + Fraction(off).limit_denominator(10 ** 6)
                dc = Fraction(1, 10 ** 6)
                st0 = state_at(body, l, f, d, cf, variant=pv)
                stp = state_at(body, l, f, d, cf + dc, variant=pv)
                stm = state_at(body, l, f, d, cf - dc, variant=pv)
                if not (st0.phase == stp.phase == stm.phase):
                    continue
                if st0.tau is not None and stp.leading != st0.leading:
                    continue
                dt = float(dc) * T
                for k in range(2):
                    note("%s: hip vel (m/s)" % tag,
                         st0.hip_vel[k] - (stp.hip_pos[k] - stm.hip_pos[k]) / (2 * dt))
                    note("%s: hip acc (m/s^2)" % tag,
                         st0.hip_acc[k] - (stp.hip_vel[k] - stm.hip_vel[k]) / (2 * dt))
        # 3. Hip path continuity at the phase changes (section 4 claims C2).
        for cb in (Fraction(0), Fraction(3, 25), Fraction(1, 2), Fraction(1, 2) + Fraction(3, 25)):
            eps = Fraction(1, 10 ** 9)
            a = state_at(body, l, f, d, (cb - eps) % 1, variant=pv)
            b = state_at(body, l, f, d, cb + eps, variant=pv)
            for k in range(2):
                note("%s: hip vel jump at phase change (m/s)" % tag, a.hip_vel[k] - b.hip_vel[k])
                note("%s: hip acc jump at phase change (m/s^2)" % tag, a.hip_acc[k] - b.hip_acc[k])
            # height jump (the blend is C0 in y; x jumps by a frame translation
            # at single -> double support, which no output depends on)
            note("%s: hip height jump at phase change (m)" % tag, a.hip_pos[1] - b.hip_pos[1])
    # 3b. Arc geometry: in single support the arc touches the floor at the
    #     centre of pressure (arc centre at height R, straight above it), and
    #     the hip moves forward by R |dphi| + (L-R) d(sin phi) (rolling).
    for i in range(13, 50):
        st = state_at(body, l, f, d, Fraction(i, 100), variant="rollover")
        ph = st.hip[LEFT][0]
        centre_y = st.hip_pos[1] - (body.L - body.R) * math.cos(ph)
        note("arc: centre height - R in single support (m)", centre_y - body.R)
        st0 = state_at(body, l, f, d, Fraction(13, 100), variant="rollover")
        cx = st.hip_pos[0] + (body.L - body.R) * math.sin(ph)
        cx0 = st0.hip_pos[0] + (body.L - body.R) * math.sin(st0.hip[LEFT][0])
        note("arc: rolls without slipping, centre dx + R dphi (m)",
             (cx - cx0) + body.R * (ph - st0.hip[LEFT][0]))
    # 4. Explicit Q formulas vs numerical Lagrangian at random states.
    rnd = random.Random(1)
    for _ in range(20):
        q = [rnd.uniform(-1, 1), rnd.uniform(0.5, 1.0)] + [rnd.uniform(-1, 1) for _ in range(4)]
        qd = [rnd.uniform(-2, 2) for _ in range(6)]
        qdd = [rnd.uniform(-20, 20) for _ in range(6)]
        st = State()
        st.th_t = [(q[2], qd[2], qdd[2]), (q[4], qd[4], qdd[4])]
        st.th_s = [(q[3], qd[3], qdd[3]), (q[5], qd[5], qdd[5])]
        hacc = (qdd[0], qdd[1])
        Qx, Qy = Q_hip(body, hacc, st)
        Qexp = [Qx, Qy]
        for s in (0, 1):
            Qexp += list(leg_angle_Q(body, hacc, st.th_t[s], st.th_s[s]))
        Qnum = numeric_Q(body, q, qd, qdd)
        for a, b in zip(Qexp, Qnum):
            note("explicit Q vs numeric Lagrangian (N or N*m)", a - b)
    # 5. Per-sample balances for every variant.
    for variant in VARIANTS:
        for i in range(SAMPLES):
            st = state_at(body, l, f, d, Fraction(i, SAMPLES - 1), variant=variant)
            o = dynamics(body, variant, st)
            F = o["F"]
            note("%s: sum F - sum m(a+g) (N)" % variant,
                 max(abs(F[0][0] + F[1][0] - o["Qhip"][0]), abs(F[0][1] + F[1][1] - o["Qhip"][1])))
            note("%s: M_hip,L + M_hip,R (N*m)" % variant, o["Mhip"][0] + o["Mhip"][1])
            # Whole-body angular momentum about the hip point (an independent
            # balance): sum_i [(P_i - h) x F_i + C_i] =
            # sum_b [(r_b - h) x m_b (a_b + g y) + I_b alpha_b].
            hacc = o["hacc"]
            lhs, rhs = 0.0, 0.0
            for s in (0, 1):
                (a, ad, add), (b, bd, bdd) = st.th_t[s], st.th_s[s]
                # point of action: the shank's end (rod variants), the centre
                # of pressure (rollover)
                P = tuple(body.lt * e(a)[k] + body.ls * e(b)[k] for k in range(2))
                if o["cop"][s] is not None:
                    P = o["cop"][s]
                lhs += cross(P, F[s]) + o["C"][s]
                rt = tuple(body.ct * e(a)[k] for k in range(2))
                rs = tuple(body.lt * e(a)[k] + body.cs * e(b)[k] for k in range(2))
                at = tuple(hacc[k] + body.ct * (ep(a)[k] * add - e(a)[k] * ad * ad) for k in range(2))
                as_ = tuple(hacc[k] + body.lt * (ep(a)[k] * add - e(a)[k] * ad * ad)
                            + body.cs * (ep(b)[k] * bdd - e(b)[k] * bd * bd) for k in range(2))
                rhs += cross(rt, (body.mt * at[0], body.mt * (at[1] + G))) + body.It * add
                rhs += cross(rs, (body.ms * as_[0], body.ms * (as_[1] + G))) + body.Is * bdd
            note("%s: angular momentum balance about hip (N*m)" % variant, lhs - rhs)
            if variant == "rollover":
                rollover_checks(body, st, o, note, i)
    # 6. Body mass sum.
    note("mass sum - M (kg)", body.m + 2 * (body.mt + body.ms) - body.M)
    for k in sorted(worst):
        sys.stderr.write("%-55s max |err| = %.3e\n" % (k, worst[k]))
    # Knee peak check (section 7 point 2): left knee peaks in 60-80 %.
    kn = [fourier(KNEE_B, KNEE_PHI, l, f, (i / 1000) / f, LEFT)[0] for i in range(1000)]
    ipk = max(range(1000), key=lambda i: kn[i])
    sys.stderr.write("left knee peak %.2f deg at %.1f %%\n" % (math.degrees(kn[ipk]), ipk / 10))


# ---------------------------------------------------------------------------
# Static hand checks (README)
# ---------------------------------------------------------------------------
def static_state(hipL, kneeL, hipR, kneeR, phases, w, body=None, variant="pendulum"):
    """A motionless posture.  For rollover the stance knee bends and the hip
    height is the arc's, y_h = R + (L - R) cos(phi) of the leg with the
    larger share (every posture used here is symmetric in double support)."""
    st = State()
    bent = (variant == "rollover")
    st.variant = variant
    st.R = body.radius(variant) if body is not None else 0.0
    st.phase = phases
    st.ground = [p != "swing" for p in phases]
    st.hip = [(hipL, 0.0, 0.0), (hipR, 0.0, 0.0)]
    st.knee = [(kneeL, 0.0, 0.0), (kneeR, 0.0, 0.0)]
    st.th_t = list(st.hip)
    st.th_s = [st.hip[s] if st.ground[s] and not bent else (st.hip[s][0] - st.knee[s][0], 0.0, 0.0)
               for s in (0, 1)]
    st.w = w
    st.hip_acc = (0.0, 0.0)
    if body is not None:
        S = 0 if w[0] >= w[1] else 1
        st.hip_pos = (0.0, st.R + (body.L - st.R) * math.cos(hipL if S == 0 else hipR))
    if "swing" in phases:
        st.tau, st.leading = None, None
    else:
        st.tau, st.leading = w[0], LEFT
    return st


def static_report():
    body = Body(LEG_LENGTH_M, BODY_MASS_KG)
    print("Body: H=%.9g lt=%.9g ls=%.9g L=%.9g" % (body.H, body.lt, body.ls, body.L))
    print("  mt=%.9g ct=%.9g It=%.9g ms=%.9g cs=%.9g Is=%.9g m=%.9g"
          % (body.mt, body.ct, body.It, body.ms, body.cs, body.Is, body.m))
    for variant in VARIANTS:
        for label, st in (("standing, single support L",
                           static_state(0, 0, 0, 0, ["single", "swing"], [1.0, 0.0], body, variant)),
                          ("standing, double support tau=0.3",
                           static_state(0, 0, 0, 0, ["lead", "trail"], [0.3, 0.7], body, variant))):
            o = dynamics(body, variant, st)
            print(variant, label, "Ftot=", o["Ftot"], "Mg=", body.M * G)
            print("   hip_ext", o["hip_ext"], "knee_ext", o["knee_ext"], "ankle", o["ankle_pf"], "F", o["F"])
        st = static_state(0.0, 0.0, math.radians(30), math.radians(60), ["single", "swing"], [1.0, 0.0],
                          body, variant)
        o = dynamics(body, variant, st)
        print(variant, "swing raised: F=", o["F"])
        print("   right hip ext %.9g  right knee ext %.9g" % (o["hip_ext"][1], o["knee_ext"][1]))
        print("   left hip ext %.9g  left knee ext %.9g  left ankle pf %.9g"
              % (o["hip_ext"][0], o["knee_ext"][0], o["ankle_pf"][0]))


def explain(variant, pct):
    body = Body(LEG_LENGTH_M, BODY_MASS_KG)
    f = CADENCE_STRIDES_PER_S
    st = state_at(body, LEG_LENGTH_M, f, DOUBLE_SUPPORT, Fraction(pct, 100), variant=variant)
    o = dynamics(body, variant, st)
    p = print
    p("variant %s, c = %s, t = %.12g s, f = %.12g /s, T = %.12g s" % (variant, pct / 100, st.t, f, 1 / f))
    p("body: H %.9g lt %.9g ls %.9g L %.9g | mt %.9g ct %.9g It %.9g | ms %.9g cs %.9g Is %.9g | m %.9g"
      % (body.H, body.lt, body.ls, body.L, body.mt, body.ct, body.It, body.ms, body.cs, body.Is, body.m))
    p("Kt %.9g Ks %.9g Jt %.9g Js %.9g Jts %.9g" % (body.Kt, body.Ks, body.Jt, body.Js, body.Jts))
    p("R used %.9g  L - R %.9g" % (st.R, body.L - st.R))
    for s in (0, 1):
        p("%s: u=%s phase=%s w=%g" % (SIDE_NAME[s], float(st.u[s]), st.phase[s], st.w[s]))
        p("   hip  phi,rate,acc = %.9g %.9g %.9g" % st.hip[s])
        p("   knee phi,rate,acc = %.9g %.9g %.9g" % st.knee[s])
        p("   thigh th = %.9g %.9g %.9g" % st.th_t[s])
        p("   shank th = %.9g %.9g %.9g" % st.th_s[s])
    p("hip pos %.9g %.9g  vel %.9g %.9g  rod acc %.9g %.9g" % (st.hip_pos + st.hip_vel + st.hip_acc))
    p("hip acc used %.9g %.9g" % o["hacc"])
    p("F_tot %.9g %.9g" % o["Ftot"])
    for s in (0, 1):
        p("%s: F = (%.9g, %.9g)  Q_thigh %.9g Q_shank %.9g  M0hip %.9g M0knee %.9g C %.9g"
          % ((SIDE_NAME[s],) + o["F"][s] + o["Q"][s] + (o["M0hip"][s], o["M0knee"][s], o["C"][s])))
        if o["cop"][s] is not None:
            p("   COP - hip (%.9g, %.9g)  shank end - hip (%.9g, %.9g)  (r_cop - r_end) x F %.9g"
              % (o["cop"][s] + o["rend"][s] + (o["lever"][s],)))
        p("   M_hip %.9g M_knee %.9g M_ankle %.9g -> hip_ext %.9g knee_ext %.9g ankle_pf %.9g"
          % (o["Mhip"][s], o["Mknee"][s], o["Mankle"][s], o["hip_ext"][s], o["knee_ext"][s],
             o["ankle_pf"][s]))


if __name__ == "__main__":
    args = sys.argv[1:]
    if args[:1] == ["--selfcheck"]:
        selfcheck()
    elif args[:1] == ["--static"]:
        static_report()
    elif args[:1] == ["--explain"]:
        explain(args[1], int(args[2]))
    else:
        write_csv(sys.stdout)
