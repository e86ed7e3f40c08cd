"""The 6-DOF plant's model record: every number the equations of motion use, resolved once.

docs/EQUATIONS.md section 17.  :func:`resolve` turns :class:`fmu_6dof.params.SixDofParams` (a preset,
its factors, the actuators) into a :class:`Model`: the mass matrix M = M_RB + M_A and its inverse,
the weight and buoyancy, and the hydrodynamic coefficients with Prestero's lumped lift terms split
so that nothing is counted twice (section 17.4): C_A(nu_r) nu_r gives the added-mass (Munk) parts,
the fin model gives the fin parts, and what is left is the body lift (``*_res``).
:func:`model_from_plant` builds the Model whose vertical plane is the 3-DOF plant's (the reduction
test, section 17.8).  Standard library only; NED signs (Prestero, Fossen).
"""
import math

from auvcore.model import GRAVITY

from .params import coefficient

__all__ = ["Model", "resolve", "model_from_plant", "mat_inverse", "kinetic_energy", "sparse_product"]


def sparse_product(mat, names, n=6):
    """A function of the n numbers ``names`` returning the n rows of ``mat`` (flat n x n, row-major) times them,
    each row ``mat[i n] a_0 + mat[i n + 1] a_1 + ...`` formed as :func:`fmu_6dof.dynamics.derivatives` forms it,
    with the terms of the zero entries left out: the same value bit for bit (docs/EQUATIONS.md 17.1).

    Why it is the same: with every argument finite a zero entry's term is a zero (+-0.0); adding a zero to a
    nonzero partial sum leaves it unchanged, and adding a nonzero term y to a zero partial sum gives y whatever
    that zero's sign, so the sum without the zero terms equals the sum with them unless it is zero (then only
    the sign of the zero could differ).  So a row that comes out zero (0.0 or -0.0) is formed again with every
    term, and so is every row when an argument is not finite (a zero entry's term is then NaN: inf * 0).  The
    entries are written into the function as literals (``repr`` of a float is that float), in the order of the
    full sums.  None when an entry is not finite (the caller then forms the full sums itself).
    """
    mat = tuple(float(v) for v in mat)
    if len(mat) != n * n or not all(math.isfinite(v) for v in mat):
        return None

    def row(i, full):
        terms = [f"({mat[i * n + j]!r}) * {a}" for j, a in enumerate(names) if full or mat[i * n + j] != 0.0]
        return " + ".join(terms) if terms else "0.0"

    out = [f"y{i}" for i in range(n)]
    lines = [f"def product({', '.join(names)}):",
             f"    if not _isfinite({' + '.join(names)}):",
             f"        return ({', '.join(row(i, True) for i in range(n))})"]
    for i in range(n):
        lines += [f"    y{i} = {row(i, False)}", f"    if not y{i}:", f"        y{i} = {row(i, True)}"]
    lines.append(f"    return ({', '.join(out)})")
    scope = {"_isfinite": math.isfinite}
    exec(compile("\n".join(lines), "<fmu_6dof.model.sparse_product>", "exec"), scope)   # noqa: S102 (floats only)
    return scope["product"]


class Model:
    """Resolved coefficients of the 6-DOF equations (NED, SI); attributes are documented in section 17."""

    __slots__ = (
        "M", "Msym", "Minv", "W", "B", "x_G", "y_G", "z_G", "x_B", "y_B", "z_B", "restoring",
        "X_uu", "X_ww", "X_qq_res", "X_wq_res", "X_vv", "X_rr_res", "X_vr_res", "surge_lateral",
        "Y_uv_res", "Y_vv", "Y_rr", "Y_ur_res",
        "Z_uw_res", "Z_ww", "Z_qq", "Z_uq_res",
        "K_pp",
        "M_qq", "M_uq_res", "M_w2", "M_uw_res", "M_uabsw", "M_wabsq", "M_ww",
        "N_rr", "N_ur_res", "N_v2", "N_uv_res", "N_uabsv", "N_vabsr", "N_vv",
        "rho", "fins", "C_L_alpha", "S_fin", "x_fin", "alpha_stall",
        "prop_D", "K_T0", "K_T1", "K_Q0", "K_Q1", "wake", "t_ded", "n_max", "surface", "hull_half", "z_surface",
        "hot", "momentum", "accel",
    )
    #: The fields derived from the others in ``__init__`` (not passed to it): ``hot`` (below); ``momentum``, the
    #: products (P, L) = Msym nu, and ``accel``, Minv f, as :func:`sparse_product` functions (None: the full sums).
    DERIVED = ("hot", "momentum", "accel")

    #: The fields the derivative reads on every call, unpacked at once (``hot``).
    HOT = ("X_uu", "X_ww", "X_qq_res", "X_wq_res", "Y_uv_res", "Y_vv", "Y_rr", "Y_ur_res", "Z_uw_res", "Z_ww",
           "Z_qq", "Z_uq_res", "K_pp", "M_qq", "M_uq_res", "M_w2", "M_uw_res", "M_uabsw", "M_wabsq", "M_ww",
           "N_rr", "N_ur_res", "N_v2", "N_uv_res", "N_uabsv", "N_vabsr", "N_vv")

    def __init__(self, **values):
        for k in self.DERIVED:
            values.pop(k, None)
        for k in self.__slots__[:-len(self.DERIVED)]:
            setattr(self, k, values.pop(k))
        if values:
            raise TypeError(f"Model has no field(s) {sorted(values)}")
        self.hot = tuple(getattr(self, k) for k in self.HOT)
        self.momentum = sparse_product(self.Msym, ("u", "v", "w", "p", "q", "r"))
        self.accel = sparse_product(self.Minv, ("fx", "fy", "fz", "fk", "fm", "fn"))

    def as_dict(self):
        return {k: getattr(self, k) for k in self.__slots__}

    def replace(self, **changes):
        """A copy with some fields changed."""
        d = self.as_dict()
        d.update(changes)
        return Model(**d)


def mat_inverse(a, n=6):
    """Inverse of the n x n matrix ``a`` (flat, row-major) by Gauss-Jordan elimination with partial pivoting."""
    m = [list(a[i * n:(i + 1) * n]) + [1.0 if j == i else 0.0 for j in range(n)] for i in range(n)]
    for col in range(n):
        piv = max(range(col, n), key=lambda r: abs(m[r][col]))
        if m[piv][col] == 0.0:
            raise ValueError("the mass matrix is singular")
        m[col], m[piv] = m[piv], m[col]
        inv = 1.0 / m[col][col]
        m[col] = [v * inv for v in m[col]]
        for r in range(n):
            if r != col and m[r][col] != 0.0:
                f = m[r][col]
                m[r] = [v - f * w for v, w in zip(m[r], m[col])]
    return tuple(v for row in m for v in row[n:])


def _mass_matrix(m, I_x, I_y, I_z, x_G, y_G, z_G, X_udot, Y_vdot, Z_wdot, K_pdot, M_qdot, N_rdot,
                 Y_rdot, Z_qdot, M_wdot, N_vdot):
    """M = M_RB + M_A (flat 6 x 6): M_RB about the body origin with r_G from it (Fossen 2021, eq 3.44 of 2011) and
    Prestero's added mass (M_A = -[X_udot ...], the cross terms Y_rdot, Z_qdot, M_wdot, N_vdot)."""
    M = [0.0] * 36
    for i, v in enumerate((m - X_udot, m - Y_vdot, m - Z_wdot, I_x - K_pdot, I_y - M_qdot, I_z - N_rdot)):
        M[7 * i] = v
    # M_RB12 = -m S(r_G), M_RB21 = m S(r_G)
    M[0 * 6 + 4], M[0 * 6 + 5] = m * z_G, -m * y_G
    M[1 * 6 + 3], M[1 * 6 + 5] = -m * z_G, m * x_G
    M[2 * 6 + 3], M[2 * 6 + 4] = m * y_G, -m * x_G
    M[3 * 6 + 1], M[3 * 6 + 2] = -m * z_G, m * y_G
    M[4 * 6 + 0], M[4 * 6 + 2] = m * z_G, -m * x_G
    M[5 * 6 + 0], M[5 * 6 + 1] = -m * y_G, m * x_G
    # M_A cross terms
    M[1 * 6 + 5] += -Y_rdot
    M[2 * 6 + 4] += -Z_qdot
    M[4 * 6 + 2] += -M_wdot
    M[5 * 6 + 1] += -N_vdot
    return tuple(M)


def _sym(M):
    return tuple(0.5 * (M[i * 6 + j] + M[j * 6 + i]) for i in range(6) for j in range(6))


def kinetic_energy(md, nu):
    """T = 1/2 nu^T M nu (J) with the model's (symmetric part of the) mass matrix."""
    S = md.Msym
    return 0.5 * sum(nu[i] * S[i * 6 + j] * nu[j] for i in range(6) for j in range(6))


def resolve(p):
    """The :class:`Model` of checked :class:`~fmu_6dof.params.SixDofParams` (docs/EQUATIONS.md 17.3-17.5).

    Prestero's lumped coefficients are split (17.4): with the fin pair's lift derivative
    K = rho C_L_alpha S_fin (two fins of 1/2 rho C_L_alpha S_fin each),

    * added mass (from C_A): Z_uq_a = -X_udot, M_uw_a = -(Z_wdot - X_udot), M_uq_a = -Z_qdot,
      Y_ur_a = X_udot, N_uv_a = Y_vdot - X_udot, N_ur_a = Y_rdot; Z_uw_a = Y_uv_a = 0;
    * fins (from the fin model at small angles): Z_uw_f = Y_uv_f = -K, Z_uq_f = K x_fin,
      M_uw_f = K x_fin, M_uq_f = -K x_fin^2, Y_ur_f = -K x_fin, N_uv_f = -K x_fin, N_ur_f = -K x_fin^2;
    * the rest, ``*_res`` = lumped - added mass - fins, is the body lift.

    Prestero's X_wq, X_qq, X_vr, X_rr, Y_wp, Y_pq, Z_vp, Z_rp, M_vp, M_rp, N_wp, N_pq are the
    added-mass Coriolis terms themselves (X_wq = Z_wdot, ...): C_A gives them, no residual.
    """
    c = lambda name: coefficient(p, name)     # noqa: E731
    m = c("m")
    W = m * GRAVITY
    B = W + c("B_minus_W")
    X_udot, Y_vdot, Z_wdot = c("X_udot"), c("Y_vdot"), c("Z_wdot")
    Y_rdot, Z_qdot, N_vdot, M_wdot = c("Y_rdot"), c("Z_qdot"), c("N_vdot"), c("M_wdot")
    M = _mass_matrix(m, c("I_x"), c("I_y"), c("I_z"), 0.0, 0.0, c("z_G"), X_udot, Y_vdot, Z_wdot,
                     c("K_pdot"), c("M_qdot"), c("N_rdot"), Y_rdot, Z_qdot, M_wdot, N_vdot)
    rho, CLa, S, xf = c("rho"), c("C_L_alpha"), c("S_fin"), c("x_fin")
    K = rho * CLa * S
    return Model(
        M=M, Msym=_sym(M), Minv=mat_inverse(M), W=W, B=B, x_G=0.0, y_G=0.0, z_G=c("z_G"),
        x_B=0.0, y_B=0.0, z_B=0.0, restoring=True,
        X_uu=c("X_uu"), X_ww=0.0, X_qq_res=0.0, X_wq_res=0.0, X_vv=0.0, X_rr_res=0.0, X_vr_res=0.0,
        surge_lateral=False,
        Y_uv_res=c("Y_uv") + K, Y_vv=c("Y_vv"), Y_rr=c("Y_rr"), Y_ur_res=c("Y_ur") - X_udot + K * xf,
        Z_uw_res=c("Z_uw") + K, Z_ww=c("Z_ww"), Z_qq=c("Z_qq"), Z_uq_res=c("Z_uq") + X_udot - K * xf,
        K_pp=c("K_pp"),
        M_qq=c("M_qq"), M_uq_res=c("M_uq") + Z_qdot + K * xf * xf, M_w2=0.0,
        M_uw_res=c("M_uw") + (Z_wdot - X_udot) - K * xf, M_uabsw=0.0, M_wabsq=0.0, M_ww=c("M_ww"),
        N_rr=c("N_rr"), N_ur_res=c("N_ur") - Y_rdot + K * xf * xf, N_v2=0.0,
        N_uv_res=c("N_uv") - (Y_vdot - X_udot) + K * xf, N_uabsv=0.0, N_vabsr=0.0, N_vv=c("N_vv"),
        rho=rho, fins=K != 0.0, C_L_alpha=CLa, S_fin=S, x_fin=xf, alpha_stall=p.fin_alpha_stall,
        prop_D=c("prop_D"), K_T0=c("K_T0"), K_T1=c("K_T1"), K_Q0=c("K_Q0"), K_Q1=c("K_Q1"),
        wake=p.wake_fraction, t_ded=p.thrust_deduction, n_max=c("n_max"),
        surface=True, hull_half=0.5 * c("L_hull"), z_surface=p.z_surface)


def model_from_plant(pp, mass=160.0):
    """The Model whose vertical plane is the 3-DOF plant's (docs/EQUATIONS.md 17.8), NED.

    ``pp`` is an :class:`fmu_plant.params.PlantParams` (read by attribute; this package does not
    import the 3-DOF plant).  Surge, heave and pitch masses are m_u, m_w, m_q, no added-mass cross
    terms (Z_qdot = M_wdot = 0), no fins, no lateral coupling; the 3-DOF plant's lumped
    coefficients become residuals net of what C(nu_r) nu_r gives (17.4, 17.8):
    X_wq_res = m_w - m_wq, Z_uq_res = m_uq - m_u, M_uw_res = -M_uw - (m_w - m_u) (the nose-down
    coefficients of even-in-q terms change sign, section 1).  The restoring terms are those of
    the 3-DOF plant's z_G and B_minus_W (weight of ``mass`` = 160 kg, Table 1).  Sway, roll and yaw
    get the heave and pitch values (never excited in the reduction).
    """
    M = _mass_matrix(mass, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, mass - pp.m_u, mass - pp.m_w, mass - pp.m_w,
                     -1.0, -pp.m_q, -pp.m_q, 0.0, 0.0, 0.0, 0.0)
    z_G = getattr(pp, "z_G", 0.0)
    BW = getattr(pp, "B_minus_W", 0.0)
    W = mass * GRAVITY
    return Model(
        M=M, Msym=_sym(M), Minv=mat_inverse(M), W=W, B=W + BW, x_G=0.0, y_G=0.0, z_G=z_G,
        x_B=0.0, y_B=0.0, z_B=0.0, restoring=(z_G != 0.0 or BW != 0.0),
        X_uu=pp.X_uu, X_ww=pp.X_ww, X_qq_res=pp.X_qq, X_wq_res=pp.m_w - pp.m_wq, X_vv=0.0, X_rr_res=0.0,
        X_vr_res=0.0, surge_lateral=False,
        Y_uv_res=pp.Z_uw, Y_vv=pp.Z_wabsw, Y_rr=0.0, Y_ur_res=0.0,
        Z_uw_res=pp.Z_uw, Z_ww=pp.Z_wabsw, Z_qq=0.0, Z_uq_res=pp.m_uq - pp.m_u,
        K_pp=0.0,
        M_qq=pp.M_qabsq, M_uq_res=pp.M_uq, M_w2=-pp.M_ww, M_uw_res=-pp.M_uw - (pp.m_w - pp.m_u),
        M_uabsw=-pp.M_uabsw, M_wabsq=-pp.M_wabsq, M_ww=-pp.M_wabsw,
        N_rr=pp.M_qabsq, N_ur_res=pp.M_uq, N_v2=0.0, N_uv_res=0.0, N_uabsv=0.0, N_vabsr=0.0, N_vv=0.0,
        rho=1030.0, fins=False, C_L_alpha=0.0, S_fin=0.0, x_fin=0.0, alpha_stall=1.0,
        prop_D=0.14, K_T0=0.0, K_T1=0.0, K_Q0=0.0, K_Q1=0.0, wake=0.0, t_ded=0.0, n_max=0.0,
        surface=False, hull_half=0.0, z_surface=0.0)

