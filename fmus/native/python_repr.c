#include "python_repr.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *python_repr(double x, char out[PYTHON_REPR_SIZE])
{
    char buffer[PYTHON_REPR_SIZE], digits[20];
    const char *p;
    int precision, exponent, n = 0, i, at = 0;
    if (isnan(x))
        return strcpy(out, "nan");
    if (isinf(x))
        return strcpy(out, x > 0.0 ? "inf" : "-inf");
    if (x == 0.0)
        return strcpy(out, signbit(x) ? "-0.0" : "0.0");
    for (precision = 1; precision < 17; precision++) {
        snprintf(buffer, sizeof buffer, "%.*e", precision - 1, x);
        if (strtod(buffer, NULL) == x)
            break;
    }
    snprintf(buffer, sizeof buffer, "%.*e", precision - 1, x);
    p = buffer;
    if (*p == '-')
        out[at++] = *p++;
    for (; *p != 'e'; p++)
        if (*p != '.')
            digits[n++] = *p;
    exponent = atoi(p + 1);
    while (n > 1 && digits[n - 1] == '0')
        n--;
    if (exponent < -4 || exponent >= 16) {
        out[at++] = digits[0];
        if (n > 1) {
            out[at++] = '.';
            for (i = 1; i < n; i++)
                out[at++] = digits[i];
        }
        snprintf(out + at, (size_t)(PYTHON_REPR_SIZE - at), "e%c%02d", exponent < 0 ? '-' : '+',
                 abs(exponent));
        return out;
    }
    if (exponent < 0) {
        out[at++] = '0';
        out[at++] = '.';
        for (i = -1; i > exponent; i--)
            out[at++] = '0';
        for (i = 0; i < n; i++)
            out[at++] = digits[i];
    } else {
        for (i = 0; i <= exponent; i++)
            out[at++] = i < n ? digits[i] : '0';
        out[at++] = '.';
        if (n <= exponent + 1)
            out[at++] = '0';
        for (i = exponent + 1; i < n; i++)
            out[at++] = digits[i];
    }
    out[at] = '\0';
    return out;
}
