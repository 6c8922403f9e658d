"""The lumped-mass model of one run (`Model`: everything the kernels need, SI) and its assembly: nodes,
springs, loads, friction, damping, time step, and the mesh's element length.

Nodes run from the surface (0) to the bit (N). Every element's stiffness is 1/∫ds/EA and every node's mass,
gravity and friction capacity are integrals over its tributary length (half of each adjacent element),
so a component boundary that falls inside an element is still honoured exactly in statics; boundaries
closer than half an element to another node are not made nodes (a sliver element would force a tiny
CFL time step). Each tool's ends are always nodes: its shock-tool spring is the element between two of them.
A string may hold several tools (`Model.tool_*`: one entry per tool, K of them; none without a tool).

The initial state is the discrete static sliding (slack-off) equilibrium at the target WOB: friction at its
limit acting up the hole on every node, WOB on the bit, hookload H on the surface node.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np

from engine.well.mud import couette_drag
from engine.td.softstring import G, TorqueDrag, equal_steps
from engine.well.string import Oscillator, Segment, profile_arrays

POINTS_PER_WAVELENGTH = 20  # below this the mesh would distort the wave at the tool's frequency
# The default mesh, chosen by the accuracy it gives (docs/model.md, "Run length, mesh and accuracy";
# tests/engine/study/test_accuracy.py):
# at least ACCURATE_POINTS_PER_WAVELENGTH elements per wavelength at the tool's frequency, and no longer than
# the tool's own elements (pulser body, shock tool: each one element). Longer pipe elements would not buy a
# larger time step — Δt is set by the tool's short stiff elements — and cost accuracy (8 m: +0.8 % DETF on
# the study case, 4 m: +0.07 %, against 1 m).
ACCURATE_POINTS_PER_WAVELENGTH = 80
NO_TOOL_ELEMENT_LENGTH = 4.0  # m, a case without an oscillator (no wave to resolve): the study case's value


@dataclass(frozen=True, eq=False)
class Model:
    """Everything the kernel needs, SI units. Arrays per node (N+1) unless noted; k per element (N)."""

    md: np.ndarray            # node measured depth, m
    mass: np.ndarray          # kg
    k: np.ndarray             # element stiffness, N/m
    load: np.ndarray          # gravity along hole (+ hookload on node 0), N, + down
    fric: np.ndarray          # friction capacity μ w_c ℓ, N (kinetic, μ_k: a sliding node)
    fric_static: np.ndarray   # the same with μ_s = ratio × μ_k, N (a node at rest)
    damp_c: np.ndarray        # viscous drag c ℓ, N·s/m
    u0: np.ndarray            # initial displacement, m
    tension0: np.ndarray      # initial element tension, N
    hookload: float           # N
    wob: float                # target WOB, N
    dt: float                 # s
    # The tools, K of them (empty arrays without a tool): tool j adds tool_amps[j]·sin(tool_omegas[j]·t +
    # tool_phases[j]) (N, rad/s, rad) on node tool_nodes[j] (−1: silenced) and minus that on
    # tool_pair_nodes[j] (−1 unless the pump-open model).
    tool_nodes: np.ndarray    # int64 (K,)
    tool_pair_nodes: np.ndarray  # int64 (K,)
    tool_amps: np.ndarray     # N (K,)
    tool_omegas: np.ndarray   # rad/s (K,)
    tool_phases: np.ndarray   # rad (K,)
    wob_th: float             # N
    inv_c_rop: float          # 1/C_ROP, N·s/m
    fixed_bit: bool
    update_contact: bool
    contact_a: np.ndarray     # w_c² = a T² + b T + c per node (update_contact option)
    contact_b: np.ndarray
    contact_c: np.ndarray
    contact_scale: np.ndarray  # friction capacity per unit contact force per length, m (update_contact)
    trib: np.ndarray          # tributary length per node, m
    element_length: float     # requested element length after any refinement, m
    notes: tuple[str, ...] = ()
    # The mean pump-open force of each tool (K,), a static pair across its shock tool, N (in `load` already).
    tool_pump_open: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def n_tools(self) -> int:
        """K, the number of tools in the string (0: a baseline)."""
        return len(self.tool_nodes)

    # The first tool's forcing (a one-tool model's): node, pair node, amplitude (N), ω (rad/s); −1 / 0.0
    # without a tool.
    @property
    def osc_node(self) -> int:
        return int(self.tool_nodes[0]) if self.n_tools else -1

    @property
    def osc_pair_node(self) -> int:
        return int(self.tool_pair_nodes[0]) if self.n_tools else -1

    @property
    def osc_amp(self) -> float:
        return float(self.tool_amps[0]) if self.n_tools else 0.0

    @property
    def osc_omega(self) -> float:
        return float(self.tool_omegas[0]) if self.n_tools else 0.0

    @property
    def pump_open_force(self) -> float:
        """The tools' mean pump-open forces summed, N (one tool: its own)."""
        return float(np.sum(self.tool_pump_open))

    @property
    def dt_over_m(self):
        return self.dt / self.mass

    @property
    def stick(self):
        return self.fric * self.dt / self.mass

    @property
    def stick_static(self):
        return self.fric_static * self.dt / self.mass

    @property
    def bit_fric_static(self):
        return float(self.fric_static[-1])

    @property
    def damp(self):
        return self.mass / (self.mass + self.damp_c * self.dt)

    @property
    def bit_fric(self):
        return float(self.fric[-1])

    @property
    def bit_damp_c(self):
        return float(self.damp_c[-1])

    @property
    def fric_coef(self):
        return self.contact_scale * self.dt / self.mass

    @property
    def n_nodes(self):
        return len(self.md)

    def kernel_args(self) -> tuple:
        """The model's arguments of the single-run kernel `dynamics.advance`, in its order: everything from k
        to dt (the 24 between the state arrays u, v and the sample count)."""
        return (self.k, self.dt_over_m, self.stick, self.stick_static, self.damp, self.load, self.mass,
                self.tool_nodes, self.tool_pair_nodes, self.tool_amps, self.tool_omegas, self.tool_phases,
                self.bit_fric,
                self.bit_fric_static, self.bit_damp_c, self.wob_th, self.inv_c_rop, self.fixed_bit,
                self.contact_a, self.contact_b, self.contact_c, self.fric_coef, self.update_contact, self.dt)


def _tools(oscillator) -> tuple[Oscillator, ...]:
    """None, one Oscillator or several, as a tuple."""
    if oscillator is None:
        return ()
    return (oscillator,) if isinstance(oscillator, Oscillator) else tuple(oscillator)


def element_length_for(requested: float | None, pipe_segments: tuple[Segment, ...],
                       oscillator) -> tuple[float, tuple[str, ...]]:
    """Element length (m) of a case's mesh, and notes: `requested` (numerics.element_length) or, if None, the
    default from accuracy. The same for the tool run and its baseline (both pass the string without the tool
    and the case's oscillator), so DETF compares two runs on one mesh. `oscillator`: None, one Oscillator or
    a tuple of them (several tools: the highest frequency and the shortest tool element set the mesh).

    A requested length that cannot resolve the wavelength λ = c_min / f (POINTS_PER_WAVELENGTH) is refined
    to λ / POINTS_PER_WAVELENGTH, with a note.
    """
    tools = _tools(oscillator)
    if not tools:
        return (NO_TOOL_ELEMENT_LENGTH if requested is None else requested), ()
    frequency = max(o.frequency for o in tools)
    wavelength = min(s.component.wave_speed for s in pipe_segments) / frequency
    if requested is None:
        tool_elements = [o.shock_tool_length for o in tools] + [o.pulser_length for o in tools
                                                                 if o.pulser_length > 0]
        return min(wavelength / ACCURATE_POINTS_PER_WAVELENGTH, *tool_elements), ()
    limit = wavelength / POINTS_PER_WAVELENGTH
    if requested > limit:
        return limit, (f"element length {requested:g} m cannot resolve the {wavelength:.0f} m wavelength at "
                       f"{frequency:g} Hz; refined to {limit:.2f} m",)
    return requested, ()


def node_distances(segments: tuple[Segment, ...], bit_depth: float, element_length: float,
                   singles: tuple[tuple[float, float], ...] = (), mesh_points: tuple[float, ...] = ()) -> np.ndarray:
    """Node positions as distances from the bit (ascending, 0 ... bit_depth).

    Each interval (lo, hi) in `singles` is meshed as one element with both ends nodes: the shock tool (its
    spring) and the pulser body (rigid at these frequencies; meshing it finer would only shrink the time step).
    `mesh_points` (distances from the bit, m) are nodes too, so that runs that differ only in where their
    tool sits can share one mesh (the union of their tool nodes: `engine.transient.shared`); a point inside
    one of this run's singles, or nearer than half an element to one of its required nodes (a sliver), is
    left out (that run then has a mesh of its own).
    """
    own = set([0.0, bit_depth, *(x for pair in singles for x in pair)])
    req = sorted(own)
    for x in sorted(set(mesh_points) - own):
        if (0.0 < x < bit_depth and not any(lo < x < hi for lo, hi in singles)
                and _nearest(req, x) >= 0.5 * element_length):
            bisect.insort(req, x)
    extra = set(req) - own
    longest_single = max((hi - lo for lo, hi in singles), default=0.0)
    keep = list(req)  # sorted
    for b in (s.bottom for s in segments[1:]):
        inside_single = any(lo < b < hi for lo, hi in singles)
        if not inside_single and _nearest(keep, b) >= 0.5 * element_length:
            bisect.insort(keep, b)
    keep = np.array(keep)
    a, b = keep[:-1], keep[1:]
    n = np.maximum(1, np.ceil((b - a) / element_length - 1e-9).astype(np.int64))
    singles = set(singles)
    for j, (lo, hi) in enumerate(zip(a.tolist(), b.tolist())):
        if (lo, hi) in singles or ((lo in extra or hi in extra) and hi - lo <= longest_single + 1e-9):
            # (an interval at a shared mesh point no longer than the tool's own elements is one element too:
            # it is another run's tool, which would otherwise be cut into slivers that shrink the time step)
            n[j] = 1
    return np.concatenate([keep[:1], equal_steps(a, b, n)])


def _nearest(points: list, x: float) -> float:
    """Distance from x to the nearest of `points` (sorted, not empty): min |x − p| over its two neighbours."""
    i = bisect.bisect_left(points, x)
    return min(abs(x - p) for p in points[max(0, i - 1):i + 1])


def _cumulative_piecewise(edges, values, x):
    """∫_{edges[0]}^{x} of a piecewise-constant function (values between edges), exact."""
    cum = np.concatenate([[0.0], np.cumsum(values * np.diff(edges))])
    return np.interp(x, edges, cum)


def assemble(segments, bit_depth, trajectory, static: TorqueDrag, mu_cased, mu_open, casing_shoe,
             buoyancy_factor, damping_per_length, oscillator, wob, wob_th, c_rop,
             element_length, time_step_safety=0.9, fixed_bit=False, update_contact=False,
             tool_active=True, plastic_viscosity=0.0, hole_diameter=0.2159, notes=(), static_friction_ratio=1.0,
             pump_open_force=0.0, mesh_points=()) -> Model:
    """Build the `Model` for one run. `static` is the slack-off soft-string solution for the same segments.

    element_length (m) is used as given: choose it with `element_length_for` (as
    `engine.transient.setup.build_model` does), so that a tool run and its baseline share the mesh. `notes`
    are carried into `Model.notes`.

    damping_per_length: c (N·s/m²), or None to derive it per node from the mud (`couette_drag`). c_rop: ROP per N of WOB above threshold (m/s/N).
    `tool_active=False` keeps the tool's geometry but silences the pulser (not the study's baseline, which
    uses the string without the tool; kept for diagnostics).
    static_friction_ratio: μ_s/μ_k (a node at rest is held by ratio × its kinetic capacity).
    oscillator: None, one Oscillator or a tuple of them (several tools in the string, none overlapping).
    pump_open_force (N): the mean pump-open force of the tool (a tuple: of each tool), a constant pair across
    its shock tool (+ down on its lower node, − on its upper node), in the static state and the run's loads.
    mesh_points: further nodes (distances from the bit, m; `node_distances`).
    """
    notes = list(notes)
    tools = _tools(oscillator)
    pump_open = (tuple(pump_open_force) if isinstance(pump_open_force, (tuple, list, np.ndarray))
                 else (pump_open_force,) * len(tools))
    singles = ()
    for o in tools:
        singles += ((o.pulser_distance, o.distance_from_bit + o.length),)
        if o.pulser_length > 0:
            singles += ((o.distance_from_bit, o.pulser_distance),)
    dist = node_distances(segments, bit_depth, element_length, singles, mesh_points)
    md = bit_depth - dist[::-1]  # surface first
    n = len(md) - 1
    edges_md, lin_mass, compliance, od = profile_arrays(segments)
    # Segment properties along MD (ascending): reverse the from-the-bit ordering.
    e_md = bit_depth - edges_md[::-1]
    m_md, c_md = lin_mass[::-1], compliance[::-1]
    cum_c = _cumulative_piecewise(e_md, c_md, md)
    elem_compliance = np.diff(cum_c)
    tops, nodes, pairs = [], [], []
    for o in tools:
        # The shock tool: the element between the tool's two end nodes is the spring k_shock.
        top_md = bit_depth - (o.distance_from_bit + o.length)
        j = int(np.argmin(np.abs(md - top_md)))
        elem_compliance[j] = 1.0 / o.shock_tool_stiffness
        tops.append(j)
        nodes.append(j + 1 if tool_active else -1)
        pairs.append(j if (tool_active and o.force_model == "pump_open") else -1)
    k = 1.0 / elem_compliance
    # Tributary bounds: midpoints between nodes, clipped at surface and bit.
    bounds = np.concatenate([[md[0]], 0.5 * (md[1:] + md[:-1]), [md[-1]]])
    trib = np.diff(bounds)
    mass = np.diff(_cumulative_piecewise(e_md, m_md, bounds))
    # Gravity along the hole and friction capacity per node: the soft-string solution's integrals over each
    # node's tributary length (interpolated between its fine grid points, which include every boundary).
    gravity = np.diff(np.interp(bounds, static.md, static.cum_gravity))
    fric = np.diff(np.interp(bounds, static.md, static.cum_friction))
    # The mean pump-open force: an internal pair, so the hookload is unchanged and only the shock tool's
    # tension (and stretch) grows by it.
    for j, force in zip(tops, pump_open):
        if force:
            gravity = gravity.copy()
            gravity[j + 1] += force
            gravity[j] -= force
    if damping_per_length is None:
        damping_per_length = couette_drag(plastic_viscosity, hole_diameter, _piecewise_at(e_md, od[::-1], md))
    damp_c = damping_per_length * trib
    # Static slack-off equilibrium on the mesh, from the bit up.
    tension = np.empty(n)
    tension[n - 1] = gravity[n] - wob - fric[n]
    for i in range(n - 1, 0, -1):
        tension[i - 1] = tension[i] + gravity[i] - fric[i]
    hookload = tension[0] + gravity[0] - fric[0]
    load = gravity.copy()
    load[0] -= hookload
    u0 = np.concatenate([[0.0], np.cumsum(tension / k)])
    # Time step: Gershgorin bound on the highest natural frequency, ω² ≤ max 2(k_left + k_right)/m,
    # so the shock-tool spring and any short element are covered; leapfrog is stable for Δt < 2/ω.
    k_sum = np.zeros(n + 1)
    k_sum[:-1] += k
    k_sum[1:] += k
    omega_max = math.sqrt(float(np.max(2.0 * k_sum / mass)))
    dt = time_step_safety * 2.0 / omega_max
    # Coefficients for the optional contact update: w_c = |T κ + w_b g_lat| per node.
    _, tan, curv = trajectory.at(md)
    g_lat = np.array([0.0, 0.0, 1.0])[None, :] - tan[:, 2:3] * tan
    wb_node = mass / trib * G * buoyancy_factor
    ca = np.einsum("ij,ij->i", curv, curv)
    cb = 2 * wb_node * np.einsum("ij,ij->i", curv, g_lat)
    cc = wb_node**2 * np.einsum("ij,ij->i", g_lat, g_lat)
    # Scale so that at the static tension the node's capacity is exactly the integrated `fric` (the run starts
    # in equilibrium); the contact then varies with tension as |T κ + w_b g_lat| at the node says.
    t_node = np.concatenate([[tension[0]], 0.5 * (tension[1:] + tension[:-1]), [tension[-1]]])
    wc0 = np.sqrt(np.maximum(ca * t_node**2 + cb * t_node + cc, 0.0))
    mu = np.where(md <= casing_shoe, mu_cased, mu_open)
    contact_scale = np.where(wc0 > 1e-9, fric / np.where(wc0 > 1e-9, wc0, 1.0), mu * trib)
    return Model(md=md, mass=mass, k=k, load=load, fric=fric, fric_static=fric * static_friction_ratio, damp_c=damp_c, u0=u0, tension0=tension,
                 hookload=float(hookload), wob=float(wob), dt=dt, tool_nodes=np.array(nodes, dtype=np.int64),
                 tool_pair_nodes=np.array(pairs, dtype=np.int64),
                 tool_amps=np.array([o.force_amplitude for o in tools], dtype=float),
                 tool_omegas=np.array([2 * math.pi * o.frequency for o in tools], dtype=float),
                 tool_phases=np.array([o.phase for o in tools], dtype=float),
                 wob_th=float(wob_th), inv_c_rop=1.0 / c_rop,
                 fixed_bit=bool(fixed_bit), update_contact=bool(update_contact), contact_a=ca, contact_b=cb,
                 contact_c=cc, contact_scale=contact_scale, trib=trib, element_length=element_length, notes=tuple(notes),
                 tool_pump_open=np.array([float(f) for f in pump_open], dtype=float))


def _piecewise_at(edges, values, x):
    """Value of a piecewise-constant function at x (right-continuous; last value at the end)."""
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(values) - 1)
    return values[idx]


def tool_table(models, offsets=None) -> tuple[np.ndarray, ...]:
    """The tools of several runs as the batched kernels take them: (tool_node, tool_pair_node, tool_amp,
    tool_omega, tool_phase), each (B, K) for B models with K = the most tools any has (at least 1); a run's
    unused slots have node −1 and amplitude 0. `offsets` (B ints): added to each run's node indices (its
    padding rows above the surface in `dynamics.advance_batch`); None: 0."""
    nb = len(models)
    width = max([1] + [m.n_tools for m in models])
    node = np.full((nb, width), -1, dtype=np.int64)
    pair = np.full((nb, width), -1, dtype=np.int64)
    amp, omega, phase = (np.zeros((nb, width)) for _ in range(3))
    for b, m in enumerate(models):
        p = 0 if offsets is None else int(offsets[b])
        kt = m.n_tools
        node[b, :kt] = np.where(m.tool_nodes >= 0, m.tool_nodes + p, -1)
        # (a silenced tool's pair is silent too, as its node)
        pair[b, :kt] = np.where((m.tool_pair_nodes >= 0) & (m.tool_nodes >= 0), m.tool_pair_nodes + p, -1)
        amp[b, :kt], omega[b, :kt], phase[b, :kt] = m.tool_amps, m.tool_omegas, m.tool_phases
    return node, pair, amp, omega, phase
