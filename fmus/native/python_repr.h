/* Python's repr() of a float, so the native FMUs' messages print values as the Python
 * FMUs' do: the shortest digits that read back as x, in fixed notation for decimal
 * exponents -4 .. 15 (with ".0" when whole), else d.ddde+XX; nan, inf, -0.0. */
#ifndef PASSIVE_ARM_PYTHON_REPR_H
#define PASSIVE_ARM_PYTHON_REPR_H

#define PYTHON_REPR_SIZE 32

/* Writes repr(x) into out and returns it. */
const char *python_repr(double x, char out[PYTHON_REPR_SIZE]);

#endif
