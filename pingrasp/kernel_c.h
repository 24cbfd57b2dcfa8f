/* pingrasp.kernel_c: what its source files share (kernel_c.c: the module and the stiffness; kernel_c_construct.c:
 * the construction; kernel_c_linalg.h: the dense linear algebra). */
#ifndef PINGRASP_KERNEL_C_H
#define PINGRASP_KERNEL_C_H
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* The sizes the stiffness routines take (pingrasp.kernel reads them as MAX_CONTACTS, MAX_JOINTS; larger grasps
 * take the numpy path): bounds on the workspace and on the time spent without the GIL. */
#define PG_MAX_CONTACTS 64
#define PG_MAX_JOINTS 512

/* A buffer taken from a Python object, released by pg_release if held. */
typedef struct {
    Py_buffer view;
    int held;
} Buf;

/* A C-contiguous buffer of `count` float64 (int64 if is_int) items, writable if asked; else a ValueError (-1). */
int pg_get_buffer(PyObject *obj, Buf *b, Py_ssize_t count, int is_int, int writable, const char *name);
void pg_release(Buf *bufs, int n);

PyObject *pg_contact_frames(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *pg_joint_jacobians(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *pg_check_numbers(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *pg_condition_numbers(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *pg_rigid_pose(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *pg_contact_inputs(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *pg_certified_positive_definite(PyObject *self, PyObject *arg);

/* the statuses of the stiffness routines */
enum { ST_OK = 0, ST_JOINT_NOT_PD = 1, ST_CONTACT_B = 2, ST_GEOMETRIC_NOT_PD = 3, ST_CONTACT_E = 4,
       ST_NOT_FINITE = 5, ST_NO_MEMORY = 6 };

#endif
