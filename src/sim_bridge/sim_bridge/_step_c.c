/* sim_bridge._step_c: a run of control ticks of sim_bridge.sim.Simulation.step in one call.
 *
 * Each row is one 10 ms control tick, and gets exactly what Simulation.step gives it in Python:
 *   1. the servos' setpoints into ctrl[0 .. N_JOINTS) (a blocked joint's: 0 rad);
 *   2. the wheel law (sim_bridge.friction.WheelFriction.update, all dry): per element e, from the dampers'
 *      velocities after the last step, h = hypot(v_along, v_across) (libm's, as numpy's np.hypot) and
 *      scale = reg / (h <= reg ? reg : h) into both dampers' ctrl: the same IEEE operations;
 *   3. mj_step nstep times, as mujoco.mj_step(model, data, nstep) does:
 *      - direct (bind() found libmujoco's symbols in the process): libmujoco's own mj_step on the model's and data's
 *        addresses, the whole run with the GIL released and MuJoCo's errors intercepted exactly as the Python
 *        binding intercepts them around its calls (a thread-local log handler that longjmps back here on an
 *        error, warnings forwarded to the handler before it), raised as mujoco.FatalError;
 *      - else through Python: mujoco.mj_step itself, one call per row.
 * Either way the same libmujoco function runs on the same state, so both give the same steps bit for bit; the
 * direct run saves the binding's per-call work (argument conversion, GIL and handler round trips).
 *
 * A row with a non-finite value is not stepped: the call returns the number of rows stepped before it,
 * and the caller raises Simulation.step's error for that row.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <string.h>

#ifdef HAVE_MUJOCO_H
#include <dlfcn.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>

#include <mujoco/mujoco.h>
#endif

enum { N_JOINTS = 7 };

#ifdef HAVE_MUJOCO_H
/* libmujoco's functions, found in the copy the mujoco package loaded (bind); NULL until then. */
static void (*direct_mj_step)(const mjModel *, mjData *) = NULL;
static mjfLogHandler (*set_tls_log_handler)(mjfLogHandler) = NULL;
static mjfLogHandler (*get_global_log_handler)(void) = NULL;
static PyObject *fatal_error = NULL; /* mujoco.FatalError */

/* The binding's interception (python/mujoco/errors.h), for the direct run. */
static _Thread_local jmp_buf error_jmp;
static _Thread_local char error_msg[2048];
static _Thread_local mjfLogHandler forward_handler = NULL;

static void
on_log(const mjLogMessage *msg)
{
    if (msg->level != mjLOG_ERROR) {
        if (forward_handler != NULL)
            forward_handler(msg);
        return;
    }
    if (msg->func != NULL)
        snprintf(error_msg, sizeof error_msg, "%s: %s", msg->func, msg->subject);
    else
        snprintf(error_msg, sizeof error_msg, "%s", msg->subject);
    longjmp(error_jmp, 1);
}
#endif

static int
get_doubles(PyObject *obj, int writable, const char *name, Py_buffer *view)
{
    if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0)) < 0)
        return -1;
    if (view->itemsize != sizeof(double) || view->format == NULL || strcmp(view->format, "d") != 0) {
        PyErr_Format(PyExc_TypeError, "%s must be a contiguous float64 buffer", name);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* Steps 1 and 2 for one row: 0 (nothing written) if a value of the row is not finite. */
static int
prepare_row(const double *row, double *ctrl, const double *vel, const char *blocked, Py_ssize_t wheel_first,
            Py_ssize_t n_elements, double reg)
{
    int finite = 1;
    for (int j = 0; j < N_JOINTS; j++)
        finite &= isfinite(row[j]) != 0;
    if (!finite)
        return 0;
    for (int j = 0; j < N_JOINTS; j++)
        ctrl[j] = blocked[j] ? 0.0 : row[j];
    if (wheel_first >= 0) {
        for (Py_ssize_t e = 0; e < n_elements; e++) {
            Py_ssize_t a = wheel_first + 2 * e;
            double h = hypot(vel[a], vel[a + 1]);
            double scale = reg / (h <= reg ? reg : h);
            ctrl[a] = scale;
            ctrl[a + 1] = scale;
        }
    }
    return 1;
}

#ifdef HAVE_MUJOCO_H
/* The direct run: rows stepped (up to the first non-finite row), or -1 with mujoco.FatalError set. */
static Py_ssize_t
step_direct(const mjModel *m, mjData *d, long nstep, const double *rows, Py_ssize_t n_rows, double *ctrl,
            const double *vel, const char *blocked, Py_ssize_t wheel_first, Py_ssize_t n_elements, double reg)
{
    volatile Py_ssize_t done_rows = 0;
    volatile int failed = 0;
    Py_BEGIN_ALLOW_THREADS
    mjfLogHandler prev_handler = set_tls_log_handler(on_log);
    mjfLogHandler old_forward = forward_handler;
    forward_handler = prev_handler != NULL ? prev_handler : get_global_log_handler();
    if (setjmp(error_jmp) == 0) {
        for (Py_ssize_t r = 0; r < n_rows && prepare_row(rows + r * N_JOINTS, ctrl, vel, blocked, wheel_first,
                                                         n_elements, reg); r++) {
            for (long k = 0; k < nstep; k++)
                direct_mj_step(m, d);
            done_rows = r + 1;
        }
    } else {
        failed = 1;
    }
    forward_handler = old_forward;
    set_tls_log_handler(prev_handler);
    Py_END_ALLOW_THREADS
    if (failed) {
        PyErr_SetString(fatal_error != NULL ? fatal_error : PyExc_RuntimeError, error_msg);
        return -1;
    }
    return done_rows;
}
#endif

/* bind(library_path, fatal_error) -> bool: find mj_step and the log-handler functions in libmujoco, the copy the
 * process has loaded already (RTLD_NOLOAD: never a second copy); fatal_error: the exception to raise (mujoco.FatalError).
 * False (and the Python path stays) where the library or a symbol is missing, or the module was built without
 * MuJoCo's headers. */
static PyObject *
bind(PyObject *Py_UNUSED(module), PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 2 || !PyUnicode_Check(args[0])) {
        PyErr_SetString(PyExc_TypeError, "bind(library_path: str, fatal_error)");
        return NULL;
    }
#ifdef HAVE_MUJOCO_H
    const char *path = PyUnicode_AsUTF8(args[0]);
    if (path == NULL)
        return NULL;
    void *lib = dlopen(path, RTLD_NOW | RTLD_NOLOAD);
    if (lib == NULL)
        Py_RETURN_FALSE;
    void *step = dlsym(lib, "mj_step"), *set_tls = dlsym(lib, "_mjPRIVATE_setTlsLogHandler"),
         *get_global = dlsym(lib, "_mjPRIVATE_getGlobalLogHandler");
    if (step == NULL || set_tls == NULL || get_global == NULL) {
        dlclose(lib);
        Py_RETURN_FALSE;
    }
    /* the handle stays open: the functions are used for the life of the process */
    direct_mj_step = (void (*)(const mjModel *, mjData *))(uintptr_t)step;
    set_tls_log_handler = (mjfLogHandler(*)(mjfLogHandler))(uintptr_t)set_tls;
    get_global_log_handler = (mjfLogHandler(*)(void))(uintptr_t)get_global;
    Py_XINCREF(args[1]);
    Py_XSETREF(fatal_error, args[1]);
    Py_RETURN_TRUE;
#else
    Py_RETURN_FALSE;
#endif
}

/* step_rows(mj_step, model, data, nstep, ctrl, velocity, wheel_first, n_elements, reg, blocked, rows) -> int
 *
 * mj_step: mujoco.mj_step (model, data: its MjModel and MjData), or None for the direct run (model, data: their
 * addresses, MjModel._address and MjData._address; after bind() returned True). ctrl: data.ctrl (writable); velocity: data.actuator_velocity; wheel_first: the first wheel damper's actuator
 * index, -1 without wheels; n_elements: elements with dampers (along, across each); reg: the law's v_reg [m/s];
 * blocked: bytes of N_JOINTS flags (non-zero: that servo gets 0 rad); rows: (n, N_JOINTS) float64 [rad]. */
static PyObject *
step_rows(PyObject *Py_UNUSED(module), PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 11) {
        PyErr_SetString(PyExc_TypeError, "step_rows takes 11 arguments");
        return NULL;
    }
    PyObject *mj_step = args[0];
    PyObject *call_args[3] = {args[1], args[2], args[3]};
    Py_ssize_t wheel_first = PyLong_AsSsize_t(args[6]);
    Py_ssize_t n_elements = PyLong_AsSsize_t(args[7]);
    double reg = PyFloat_AsDouble(args[8]);
    if (PyErr_Occurred())
        return NULL;
    char *blocked;
    Py_ssize_t n_blocked;
    if (PyBytes_AsStringAndSize(args[9], &blocked, &n_blocked) < 0)
        return NULL;
    if (n_blocked != N_JOINTS) {
        PyErr_Format(PyExc_ValueError, "blocked must be %d bytes, got %zd", N_JOINTS, n_blocked);
        return NULL;
    }
    Py_buffer ctrl_view, vel_view, rows_view;
    if (get_doubles(args[4], 1, "ctrl", &ctrl_view) < 0)
        return NULL;
    if (get_doubles(args[5], 0, "velocity", &vel_view) < 0) {
        PyBuffer_Release(&ctrl_view);
        return NULL;
    }
    if (get_doubles(args[10], 0, "rows", &rows_view) < 0) {
        PyBuffer_Release(&ctrl_view);
        PyBuffer_Release(&vel_view);
        return NULL;
    }
    PyObject *result = NULL;
    Py_ssize_t n_ctrl = ctrl_view.len / (Py_ssize_t)sizeof(double);
    Py_ssize_t n_vel = vel_view.len / (Py_ssize_t)sizeof(double);
    Py_ssize_t n_values = rows_view.len / (Py_ssize_t)sizeof(double);
    if (n_values % N_JOINTS != 0 || n_ctrl < N_JOINTS
        || (wheel_first >= 0 && (wheel_first + 2 * n_elements > n_ctrl || wheel_first + 2 * n_elements > n_vel))) {
        PyErr_SetString(PyExc_ValueError, "step_rows: rows must be (n, 7); ctrl and velocity must hold the dampers");
        goto done;
    }
    double *ctrl = (double *)ctrl_view.buf;
    const double *vel = (const double *)vel_view.buf;
    const double *rows = (const double *)rows_view.buf;
    Py_ssize_t n_rows = n_values / N_JOINTS, stepped = 0;
    if (mj_step == Py_None) {
#ifdef HAVE_MUJOCO_H
        if (direct_mj_step == NULL) {
            PyErr_SetString(PyExc_RuntimeError, "step_rows: mj_step None, but bind() found no libmujoco");
            goto done;
        }
        const mjModel *m = (const mjModel *)PyLong_AsVoidPtr(args[1]);
        mjData *d = (mjData *)PyLong_AsVoidPtr(args[2]);
        long nstep = PyLong_AsLong(args[3]);
        if (PyErr_Occurred())
            goto done;
        if (m == NULL || d == NULL || nstep < 1) {
            PyErr_SetString(PyExc_ValueError, "step_rows: direct needs the model's and data's addresses, nstep >= 1");
            goto done;
        }
        stepped = step_direct(m, d, nstep, rows, n_rows, ctrl, vel, blocked, wheel_first, n_elements, reg);
        if (stepped < 0)
            goto done;
#else
        PyErr_SetString(PyExc_RuntimeError, "step_rows: built without MuJoCo's headers, mj_step must be given");
        goto done;
#endif
    } else {
        for (; stepped < n_rows; stepped++) {
            if (!prepare_row(rows + stepped * N_JOINTS, ctrl, vel, blocked, wheel_first, n_elements, reg))
                break;
            PyObject *none = PyObject_Vectorcall(mj_step, call_args, 3, NULL);
            if (none == NULL)
                goto done;
            Py_DECREF(none);
        }
    }
    result = PyLong_FromSsize_t(stepped);
done:
    PyBuffer_Release(&ctrl_view);
    PyBuffer_Release(&vel_view);
    PyBuffer_Release(&rows_view);
    return result;
}

static PyMethodDef methods[] = {
    {"bind", (PyCFunction)(void (*)(void))bind, METH_FASTCALL,
     "bind(library_path, fatal_error) -> bool: step_rows may run libmujoco's mj_step directly (see the module source)."},
    {"step_rows", (PyCFunction)(void (*)(void))step_rows, METH_FASTCALL,
     "step_rows(mj_step, model, data, nstep, ctrl, velocity, wheel_first, n_elements, reg, blocked, rows) -> "
     "rows stepped: Simulation.step for each row, in C (see the module source)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_step_c", NULL, -1, methods};

PyMODINIT_FUNC
PyInit__step_c(void)
{
    return PyModule_Create(&module);
}
