"""The batch engine's kernel, as a module file that is never imported under this name.

`batch.compiled_kernel` copies this file into the numba cache folder once per (law, number of
sub-steps) and imports the copy with the law's stages bound as its globals (`jit.cached_kernel_
module`): numba caches module-level functions of a file, not closures, so the copy's compiled
code is read back from disk by every later process instead of being compiled again.

Globals bound by `batch.compiled_kernel`: numba, np, HomingSetup, PlantConditions, blade_angle_terms,
thrusters_working, BLOCK,
the work-array rows STATE, OLD, COSTS, COMMANDS, COEFFS, the stages control, account, advance
(`closed_loop.make_loop_stages`), the row getters coeffs_of, state_of, old_state_of, costs_of,
n_coeffs and substeps (a compile-time constant, so that LLVM can vectorise the loops over a
block: they hold no loop of unknown length).
"""
# ruff: noqa: F821  (the globals above are bound before this file runs)


@numba.njit(error_model="numpy", fastmath=True, inline="always")
def account_block(i, w, working, setup, plant, power, angles):
    """Sample i of the costs of every lane of the block (`account`)."""
    for j in range(BLOCK):
        c, _ = account(
            i,
            old_state_of(w, j),
            costs_of(w, j),
            w[COMMANDS * BLOCK + j],
            w[(COMMANDS + 1) * BLOCK + j],
            working,
            setup,
            plant,
            power,
            angles,
        )
        for k in range(4):
            w[(COSTS + k) * BLOCK + j] = c[k]


# fastmath=True: with every fast-math flag (and only then) LLVM calls SVML's low-accuracy sin and
# cos, which take half the time of the high-accuracy ones (perf: 14 % of the engine's samples
# before); with reassociation the engine ran at a median 1.7e8 trajectory-steps/s against 1.24e8
# strict, in paired runs. Over 6000 trajectories J_ISE moved by at most 7.3e-13 relative, J_E by
# 5e-15, reach indices not at all. nnan/ninf promise no NaN or inf: the inputs are checked
# finite before the call, and a diverging run still ends in NaN costs (a test).
@numba.njit(error_model="numpy", fastmath=True, cache=True)
def run_block(ic, coeffs, setup, conditions, plant, power, out):
    """All n + 1 samples of BLOCK trajectories; ic (6, BLOCK), coeffs (n_coeffs, BLOCK), out (4, BLOCK)."""
    setup = HomingSetup(setup.x_r, setup.y_r, setup.dT, setup.n_steps, PlantConditions(substeps, *conditions[1:]),
                        setup.R_f)
    angles = blade_angle_terms(power)
    failed, fault_time = setup.conditions.failed_thruster, setup.conditions.fault_time
    # One work array of constant shape (rows STATE.. above). Constant strides let LLVM prove
    # that the lanes j do not overlap, so it vectorises each j loop across trajectories.
    # Two loops per step instead of one: control + advance share sin/cos(psi), and each
    # body is short enough for the core to overlap the latency of several lanes.
    w = np.empty((COEFFS + n_coeffs) * BLOCK)
    w[: 6 * BLOCK] = ic.ravel()
    w[COSTS * BLOCK : (COSTS + 2) * BLOCK] = 0.0
    w[(COSTS + 2) * BLOCK : (COSTS + 4) * BLOCK] = -1.0
    w[COEFFS * BLOCK :] = coeffs.ravel()
    for i in range(setup.n_steps + 1):
        for j in range(BLOCK):
            s = state_of(w, j)
            a_port, a_stbd = control(s, coeffs_of(w, j), setup, plant)
            new = advance(i, s, a_port, a_stbd, setup, plant)
            for k in range(6):
                w[(OLD + k) * BLOCK + j] = s[k]
                w[(STATE + k) * BLOCK + j] = new[k]
            w[COMMANDS * BLOCK + j] = a_port
            w[(COMMANDS + 1) * BLOCK + j] = a_stbd
        # the thrusters working at t_i as constants, one loop each, so that a failed thruster's
        # L-model is compiled out: given as variables, LLVM predicated it, computing both
        # thrusters' power in every lane and throwing one away
        port, starboard = thrusters_working(failed, fault_time, i * setup.dT)
        if port and starboard:
            account_block(i, w, (1.0, 1.0), setup, plant, power, angles)
        elif port:
            account_block(i, w, (1.0, 0.0), setup, plant, power, angles)
        elif starboard:
            account_block(i, w, (0.0, 1.0), setup, plant, power, angles)
        else:
            account_block(i, w, (0.0, 0.0), setup, plant, power, angles)
    out[:3] = w[COSTS * BLOCK : (COSTS + 3) * BLOCK].reshape(3, BLOCK)
    out[3] = w[(COSTS + 3) * BLOCK : (COSTS + 4) * BLOCK] + 1.0


@numba.njit(parallel=True, cache=True)
def kernel(ic, coeffs, setup, conditions, plant, power, out):
    """`setup` is the HomingSetup with 0 for its conditions, which come apart: a parallel loop
    takes no tuple that holds a tuple."""
    for b in numba.prange(ic.shape[0]):
        run_block(ic[b], coeffs[b], setup, conditions, plant, power, out[b])
