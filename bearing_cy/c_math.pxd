# Tier 1: C declarations only.
cdef extern from "math.h" nogil:
    double sqrt(double x)
    double sin(double x)
    double cos(double x)
    double exp(double x)
    double log(double x)
    double log1p(double x)
    double expm1(double x)
    double pow(double x, double y)
    double cbrt(double x)
    double fabs(double x)
    double floor(double x)
    double frexp(double x, int* e)
    double nearbyint(double x)
    bint isfinite(double x)
    double M_PI
