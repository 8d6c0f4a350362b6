/* sim_bridge._step_c: a run of control ticks of sim_bridge.sim.Simulation.step in one call.
 *
 * Each row is one 10 ms control tick, and gets exactly what Simulation.step gives it in Python:
 *   1. the servos' setpoints into ctrl[0 .. N_JOINTS) (a blocked joint's: 0 rad);
 *   2. the wheel law (sim_bridge.friction.WheelFriction.update, all dry): per element e, from the dampers'
 *      velocities after the last step, h = hypot(v_along, v_across) (libm's, as numpy's np.hypot) and
 *      scale = reg / (h <= reg ? reg : h) into both dampers' ctrl: the same IEEE operations;
 *   3. mujoco.mj_step(model, data, nstep), called through Python: MuJoCo's own error handling and its
 *      release of the GIL stay as they are.
 * What is left per tick is that one call, so a run of ticks costs about what bare mj_step costs.
 *
 * A row with a non-finite value is not stepped: the call returns the number of rows stepped before it,
 * and the caller raises Simulation.step's error for that row.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <string.h>

enum { N_JOINTS = 7 };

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

/* step_rows(mj_step, model, data, nstep, ctrl, velocity, wheel_first, n_elements, reg, blocked, rows) -> int
 *
 * ctrl: data.ctrl (writable); velocity: data.actuator_velocity; wheel_first: the first wheel damper's actuator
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
    for (; stepped < n_rows; stepped++) {
        const double *row = rows + stepped * N_JOINTS;
        int finite = 1;
        for (int j = 0; j < N_JOINTS; j++)
            finite &= isfinite(row[j]) != 0;
        if (!finite)
            break;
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
        PyObject *none = PyObject_Vectorcall(mj_step, call_args, 3, NULL);
        if (none == NULL)
            goto done;
        Py_DECREF(none);
    }
    result = PyLong_FromSsize_t(stepped);
done:
    PyBuffer_Release(&ctrl_view);
    PyBuffer_Release(&vel_view);
    PyBuffer_Release(&rows_view);
    return result;
}

static PyMethodDef methods[] = {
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
