from collections.abc import Sequence

import numpy as np

from steadyarm.stabilizer.torque_optimizer import OptimizedTorque

def tick_input_check(
    bounds: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    request: np.ndarray,
    measured: np.ndarray,
    contacts: np.ndarray,
) -> int: ...
def momentum_reset(
    M: np.ndarray,
    n: np.ndarray,
    dq: np.ndarray,
    lo: int,
    M_prev: np.ndarray,
    n_prev: np.ndarray,
    dq_prev: np.ndarray,
) -> None: ...
def momentum_step(
    M: np.ndarray,
    n: np.ndarray,
    dq: np.ndarray,
    lo: int,
    tau: np.ndarray,
    dt: float,
    gain: np.ndarray,
    M_prev: np.ndarray,
    n_prev: np.ndarray,
    dq_prev: np.ndarray,
    r: np.ndarray,
) -> None: ...
def latch_update(
    tau_fil: np.ndarray,
    contact_on: np.ndarray,
    contact_off: np.ndarray,
    collision: np.ndarray | None,
    latched: np.ndarray,
) -> int: ...
def joint_stop_filter(
    q_arm: np.ndarray,
    near_lower: np.ndarray,
    near_upper: np.ndarray,
    residual: np.ndarray,
    out: np.ndarray,
) -> int: ...
def rate_filter(
    acc: np.ndarray,
    dq: np.ndarray,
    dq_prev: np.ndarray,
    keep: float,
    gain: np.ndarray,
) -> None: ...
def task_limit(
    H: np.ndarray,
    h: np.ndarray,
    sign: np.ndarray,
    J: np.ndarray,
    ee_point: np.ndarray,
    com: np.ndarray,
    reference: np.ndarray,
    mg: np.ndarray,
    g: np.ndarray,
    request: np.ndarray,
    limits: np.ndarray,
    fraction: float,
    tau: np.ndarray,
) -> tuple[float, float, bool] | None: ...
def torque_rows(
    H: np.ndarray,
    h: np.ndarray,
    sign: np.ndarray,
    J: np.ndarray,
    ee_point: np.ndarray,
    com: np.ndarray,
    reference: np.ndarray,
    mg: np.ndarray,
    g: np.ndarray,
    fraction: float,
    A: np.ndarray,
    b: np.ndarray,
    N: np.ndarray,
) -> float | None: ...
def segment_point(
    normal: np.ndarray, offset: float, start: np.ndarray, end: np.ndarray, out: np.ndarray
) -> bool: ...
def free_motion_limit(
    M_aa: np.ndarray,
    b_a: np.ndarray,
    Ag: np.ndarray,
    dAg: np.ndarray,
    dq: np.ndarray,
    lo: int,
    com: np.ndarray,
    reference: np.ndarray,
    bias: np.ndarray,
    Hc: np.ndarray,
    hc: np.ndarray,
    request: np.ndarray,
    fraction: float,
    tau: np.ndarray,
) -> tuple[float, bool] | None: ...
def euclidean_adjust(
    A: np.ndarray,
    b: np.ndarray,
    g: np.ndarray,
    request: np.ndarray,
    active: tuple[int, ...],
    max_iterations: int,
    tau: np.ndarray,
    coarse: np.ndarray,
) -> tuple[bool, bool, int, float]: ...
def euclidean_limit(
    Ht: np.ndarray,
    h: np.ndarray,
    sign: np.ndarray,
    J: np.ndarray,
    ee_point: np.ndarray,
    com: np.ndarray,
    reference: np.ndarray,
    mg: np.ndarray,
    g: np.ndarray,
    fraction: float,
    request: np.ndarray,
    optima: Sequence[OptimizedTorque],
    max_iterations: int,
    A: np.ndarray,
    b: np.ndarray,
    N: np.ndarray,
    tau: np.ndarray,
    coarse: np.ndarray,
) -> tuple[float, bool, bool, int, float, float] | None: ...
def coplanar_facets(
    R: np.ndarray, points: np.ndarray, friction: np.ndarray, G: np.ndarray, sides: int
) -> np.ndarray | None: ...
def null_directions(guess: np.ndarray, gram: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...
def face_rank(
    G: np.ndarray,
    V: np.ndarray,
    sizes: Sequence[int],
    loaded: Sequence[int],
    tol: float,
    rel: float,
) -> np.ndarray: ...
def first_rows(R: np.ndarray) -> np.ndarray: ...
def row_max(A: np.ndarray, B: np.ndarray) -> np.ndarray: ...
def ridges_paired(simplices: np.ndarray) -> bool: ...
def rigid_body_model(
    joints: tuple[int, ...],
    values: np.ndarray,
    gravity: np.ndarray,
    armature: np.ndarray,
    arm: tuple[int, ...],
    ee_joint: int,
    ee_placement: np.ndarray,
) -> object: ...
def rigid_body_arm_terms(
    model: object,
    q: np.ndarray,
    ee_point: np.ndarray,
    com: np.ndarray,
    J: np.ndarray,
    g: np.ndarray,
    R: np.ndarray,
) -> None: ...
def rigid_body_arm_dynamics(
    model: object, q: np.ndarray, dq: np.ndarray, M: np.ndarray, n: np.ndarray
) -> None: ...
