"""Elementary functions that give the same bits on every CPU.

*Why this module exists.* numpy does not compute ``sin``, ``cos``, ``exp``, ``log``,
``arctan2`` ... of float64 the same way on every machine: on a CPU with AVX-512 it calls Intel's
SVML kernels, elsewhere the C library's ``libm``, and glibc's ``libm`` itself picks an FMA or a
non-FMA variant of each function from the CPU it runs on (with
``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX`` about 0.05 % of ``np.sin``, ``np.cos``,
``np.exp``, ``np.arctan2`` and ``np.log`` results change in the last bit). A simulation built
on them is therefore reproducible only on the CPU it ran on. The functions here are written
with IEEE-754 basic operations only: ``+``, ``-``, ``*``, ``/``, ``sqrt``, comparisons, exact
scalings by powers of two and bit manipulations of the float64 encoding. Each of these is
correctly rounded (or exact) on every IEEE-754 machine, so the same inputs give the same bits
everywhere, provided nothing fuses ``a * b + c`` into one FMA; numba enables no fast-math
flag unless asked, so LLVM never contracts the code below (``tests/test_numerics.py`` compiles
it for an AVX-512 CPU and finds no FMA instruction).

*Contract.* For the same float64 inputs every function returns the same float64 bits on any
IEEE-754 machine (x86 with or without FMA/AVX2/AVX-512, ARM, ...), whatever numpy, glibc or
the CPU would do. Every NaN result is the canonical quiet NaN ``0x7FF8000000000000`` (IEEE-754
leaves the sign and payload of a NaN made by an invalid operation to the hardware: x86 makes a
negative one, ARM a positive one, so fdlibm's ``x - x`` is not used for it).

*Accuracy.* The algorithms are Sun's fdlibm as maintained in FreeBSD's msun (files named
beside each function), ported operation for operation: except where noted they gave the bits
of FreeBSD's C code (compiled with ``gcc -ffp-contract=off``) on 200,000 inputs per range
when this module was written. sin and cos take any finite argument (Payne-Hanek reduction,
``k_rem_pio2.c``, beyond 2**20 π/2). Their errors are below 1 ulp. Measured against mpmath
(the correctly rounded reference) on 2,000 random inputs per range (``tests/test_numerics.py``),
the largest errors are, in ulp: sin 0.70 and cos 0.69 (on [-4π, 4π], [-1e5, 1e5] and ±1e6 to
1e308), exp 0.79 (on [-745, 709]), log 0.74 (near 1; 0.50 log-uniform on 1e-300 to 1e300 and
on subnormals), arctan 0.71, arctan2 0.67, hypot 0.82.

Differences from the C code: ``e_rem_pio2.c``'s shortcuts for ``|x| < 9π/4`` are left out
(the general path gave the same bits on all test angles); :func:`atan2_` carries the rounding
errors of ``y / x`` and of ``π - atan`` in a double-double tail (fdlibm's ``e_atan2.c`` errs
by up to 1.1 ulp on the test inputs); :func:`hypot_` reads the high words again after scaling
a subnormal leg (fdlibm's errs by up to 1.01 ulp there); NaN results are canonical (above).

*Against numpy.* glibc's functions are nearly correctly rounded (on the same inputs their
largest error is 0.51 ulp, 0.66 for hypot of subnormals), fdlibm's only faithfully: its
polynomials alone are off by up to 2**-58 (1/32 ulp) and its final sums by more, so a few
percent of its results round the other way. Against numpy with glibc 2.36, on 100,000 random
inputs per range, the results differ by at most 1 ulp and are identical for about 97 % (sin,
cos, arctan2), 97.5 % (log near 1; 99.9 % elsewhere), 93 to 95 % (hypot), 92.5 % (arctan on
[-4, 4]) and 90 % (exp). fdlibm's ``exp(1.0)`` is 2.7182818284590455, for example, one ulp
above glibc's 2.718281828459045.

*Layout.* The scalar kernels ``sin_``, ``cos_``, ``sincos_``, ``exp_``, ``log_``, ``atan_``,
``atan2_`` and ``hypot_`` (trailing underscore) are numba functions for other numba code; the
array functions ``sin``, ``cos``, ``exp``, ``log``, ``arctan``, ``arctan2``, ``hypot`` and
``sinc`` wrap them; :func:`standard_normal` and :func:`normal` draw normal variates from a
numpy Generator's uniforms with them. The first import compiles everything (some seconds);
``cache=True`` keeps the machine code in ``__pycache__`` for later processes. Speed is
numpy's, within a factor of two either way (``log`` is the slowest, 1.8 times numpy's).

*Licence of the ported algorithms.* The kernels are ports of fdlibm / FreeBSD msun
(``k_sin.c``, ``k_cos.c``, ``e_rem_pio2.c``, ``k_rem_pio2.c``, ``s_sin.c``, ``s_cos.c``,
``e_exp.c``, ``e_log.c``, ``s_atan.c``, ``e_atan2.c``, ``e_hypot.c``), which carry this notice:

    Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.

    Developed at SunSoft, a Sun Microsystems, Inc. business.
    Permission to use, copy, modify, and distribute this
    software is freely granted, provided that this notice
    is preserved.

(``e_exp.c``: Copyright (C) 2004 by Sun Microsystems, Inc., same terms; ``e_rem_pio2.c``
optimised by Bruce D. Evans.)
"""

import math
import struct

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

__all__ = [
    "arctan",
    "arctan2",
    "atan2_",
    "atan_",
    "cos",
    "cos_",
    "exp",
    "exp_",
    "hypot",
    "hypot_",
    "log",
    "log_",
    "matmul",
    "matmul_reference",
    "normal",
    "sin",
    "sin_",
    "sinc",
    "sincos_",
    "standard_normal",
]

# ---------------------------------------------------------------------------------------------
# The float64 encoding: fdlibm's GET_HIGH_WORD / GET_LOW_WORD / INSERT_WORDS.
# ---------------------------------------------------------------------------------------------


def _dbl(hi, lo=0):
    """The float64 whose encoding has high word ``hi`` and low word ``lo`` (fdlibm's hex)."""
    return struct.unpack("<d", struct.pack("<Q", (hi << 32) | lo))[0]


@intrinsic
def _bits(typingctx, x):
    """The encoding of a float64 as an int64 (an LLVM bitcast: no arithmetic)."""
    if x != types.float64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@intrinsic
def _from_bits(typingctx, i):
    """The float64 whose encoding is the int64 ``i`` (an LLVM bitcast: no arithmetic)."""
    if not isinstance(i, types.Integer):
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


_KERNEL = {"cache": True, "error_model": "numpy", "inline": "always"}


@njit(**_KERNEL)
def _hi(x):
    # GET_HIGH_WORD: the high 32 bits, sign-extended as fdlibm's int32_t.
    return _bits(x) >> 32


@njit(**_KERNEL)
def _lo(x):
    # GET_LOW_WORD: the low 32 bits, unsigned.
    return _bits(x) & 0xFFFFFFFF


@njit(**_KERNEL)
def _words(hi, lo):
    # INSERT_WORDS(x, hi, lo).
    return _from_bits((hi << 32) | lo)


@njit(**_KERNEL)
def _pow2(k):
    # 2**k, exactly, for -1022 <= k <= 1023 (a normal number).
    return _from_bits((k + 1023) << 52)


_NAN = float("nan")  # the canonical quiet NaN, 0x7FF8000000000000
_INF = float("inf")

# ---------------------------------------------------------------------------------------------
# sin and cos on [-π/4, π/4]: k_sin.c, k_cos.c
# ---------------------------------------------------------------------------------------------

# sin(x) ~ x + S1 x^3 + ... + S6 x^13 on [0, π/4], |error| < 2^-58 (k_sin.c)
_S1 = _dbl(0xBFC55555, 0x55555549)  # -1.66666666666666324348e-01
_S2 = _dbl(0x3F811111, 0x1110F8A6)  # 8.33333333332248946124e-03
_S3 = _dbl(0xBF2A01A0, 0x19C161D5)  # -1.98412698298579493134e-04
_S4 = _dbl(0x3EC71DE3, 0x57B1FE7D)  # 2.75573137070700676789e-06
_S5 = _dbl(0xBE5AE5E6, 0x8A2B9CEB)  # -2.50507602534068634195e-08
_S6 = _dbl(0x3DE5D93A, 0x5ACFD57C)  # 1.58969099521155010221e-10

# cos(x) ~ 1 - x^2/2 + C1 x^4 + ... + C6 x^14 on [0, π/4], |error| < 2^-58 (k_cos.c)
_C1 = _dbl(0x3FA55555, 0x5555554C)  # 4.16666666666666019037e-02
_C2 = _dbl(0xBF56C16C, 0x16C15177)  # -1.38888888888741095749e-03
_C3 = _dbl(0x3EFA01A0, 0x19CB1590)  # 2.48015872894767294178e-05
_C4 = _dbl(0xBE927E4F, 0x809C52AD)  # -2.75573143513906633035e-07
_C5 = _dbl(0x3E21EE9E, 0xBDB4B1C4)  # 2.08757232129817482790e-09
_C6 = _dbl(0xBDA8FAE9, 0xBE8838D4)  # -1.13596475577881948265e-11


@njit(**_KERNEL)
def _k_sin(x, y, iy):
    # k_sin.c: sin(x + y) for |x| <= π/4, y the tail of x (iy == 0: y is 0).
    # r = x^3 (S2 + x^2 (S3 + ...)); sin(x + y) ~ x + (S1 x^3 + (x^2 (r - y/2) + y))
    z = x * x
    w = z * z
    r = _S2 + z * (_S3 + z * _S4) + z * w * (_S5 + z * _S6)
    v = z * x
    if iy == 0:
        return x + v * (_S1 + z * r)
    return x - ((z * (0.5 * y - v * r) - y) - v * _S1)


@njit(**_KERNEL)
def _k_cos(x, y):
    # k_cos.c: cos(x + y) for |x| <= π/4, y the tail of x.
    # cos(x + y) ~ w + (((1 - w) - x^2/2) + (x^2 r - x y)), w = 1 - x^2/2 rounded
    z = x * x
    w = z * z
    r = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - x * y))


# ---------------------------------------------------------------------------------------------
# Argument reduction x = n π/2 + (y0 + y1): e_rem_pio2.c, k_rem_pio2.c
# ---------------------------------------------------------------------------------------------

_INVPIO2 = _dbl(0x3FE45F30, 0x6DC9C883)  # 53 bits of 2/π, 6.36619772367581382433e-01
_PIO2_1 = _dbl(0x3FF921FB, 0x54400000)  # first 33 bits of π/2
_PIO2_1T = _dbl(0x3DD0B461, 0x1A626331)  # π/2 - PIO2_1
_PIO2_2 = _dbl(0x3DD0B461, 0x1A600000)  # second 33 bits of π/2
_PIO2_2T = _dbl(0x3BA3198A, 0x2E037073)  # π/2 - (PIO2_1 + PIO2_2)
_PIO2_3 = _dbl(0x3BA3198A, 0x2E000000)  # third 33 bits of π/2
_PIO2_3T = _dbl(0x397B839A, 0x252049C1)  # π/2 - (PIO2_1 + PIO2_2 + PIO2_3)
_TOINT = _dbl(0x43380000)  # 0x1.8p52: (t + TOINT) - TOINT rounds t to an integer
_TWO24 = _dbl(0x41700000)  # 2^24
_TWON24 = _dbl(0x3E700000)  # 2^-24

# k_rem_pio2.c: 2/π in 24-bit chunks, ipio2[i] * 2^(-24 (i + 1)); 66 chunks cover float64.
_IPIO2 = np.array(
    [
        0xA2F983, 0x6E4E44, 0x1529FC, 0x2757D1, 0xF534DD, 0xC0DB62,
        0x95993C, 0x439041, 0xFE5163, 0xABDEBB, 0xC561B7, 0x246E3A,
        0x424DD2, 0xE00649, 0x2EEA09, 0xD1921C, 0xFE1DEB, 0x1CB129,
        0xA73EE8, 0x8235F5, 0x2EBB44, 0x84E99C, 0x7026B4, 0x5F7E41,
        0x3991D6, 0x398353, 0x39F49C, 0x845F8B, 0xBDF928, 0x3B1FF8,
        0x97FFDE, 0x05980F, 0xEF2F11, 0x8B5A0A, 0x6D1F6D, 0x367ECF,
        0x27CB09, 0xB74F46, 0x3F669E, 0x5FEA2D, 0x7527BA, 0xC7EBE5,
        0xF17B3D, 0x0739F7, 0x8A5292, 0xEA6BFB, 0x5FB11F, 0x8D5D08,
        0x560330, 0x46FC7B, 0x6BABF0, 0xCFBC20, 0x9AF436, 0x1DA9E3,
        0x91615E, 0xE61B08, 0x659985, 0x5F14A0, 0x68408D, 0xFFD880,
        0x4D7327, 0x310606, 0x1556CA, 0x73A8C9, 0x60E27B, 0xC08C6B,
    ],
    dtype=np.int64,
)  # fmt: skip

# k_rem_pio2.c: π/2 in 24-bit chunks.
_PIO2 = np.array(
    [
        _dbl(0x3FF921FB, 0x40000000),  # 1.57079625129699707031e+00
        _dbl(0x3E74442D, 0x00000000),  # 7.54978941586159635335e-08
        _dbl(0x3CF84698, 0x80000000),  # 5.39030252995776476554e-15
        _dbl(0x3B78CC51, 0x60000000),  # 3.28200341580791294123e-22
        _dbl(0x39F01B83, 0x80000000),  # 1.27065575308067607349e-29
        _dbl(0x387A2520, 0x40000000),  # 1.22933308981111328932e-36
        _dbl(0x36E38222, 0x80000000),  # 2.73370053816464559624e-44
        _dbl(0x3569F31D, 0x00000000),  # 2.16741683877804819444e-51
    ]
)


@njit(**_KERNEL)
def _rem_pio2_medium(x, ix):
    # e_rem_pio2.c, medium size (|x| ~< 2^20 π/2): n = rint(x 2/π), then x - n π/2 with π/2
    # in three pieces of 33 bits, each used only when the previous left too few good bits
    # (the exponent of y0 fell more than 16, then 49, below that of x).
    fn = (x * _INVPIO2 + _TOINT) - _TOINT
    n = int(fn)
    r = x - fn * _PIO2_1
    w = fn * _PIO2_1T  # 1st round, good to 85 bits
    j = ix >> 20
    y0 = r - w
    i = j - ((_hi(y0) >> 20) & 0x7FF)
    if i > 16:  # 2nd round, good to 118 bits
        t = r
        w = fn * _PIO2_2
        r = t - w
        w = fn * _PIO2_2T - ((t - r) - w)
        y0 = r - w
        i = j - ((_hi(y0) >> 20) & 0x7FF)
        if i > 49:  # 3rd round, 151 bits: covers all float64 of this size
            t = r
            w = fn * _PIO2_3
            r = t - w
            w = fn * _PIO2_3T - ((t - r) - w)
            y0 = r - w
    y1 = (r - y0) - w
    return n, y0, y1


@njit(cache=True, error_model="numpy")
def _k_rem_pio2(x, e0, nx):
    # k_rem_pio2.c with prec = 1 (53 bits): Payne-Hanek. x[0..nx-1] are 24-bit chunks of |x|
    # (x[0] scaled by 2^e0); returns (n mod 8, y0, y1) with |x| = n π/2 + y0 + y1. Every
    # product and sum of chunks below is exact (integers below 2^53), or the same rounded
    # float64 operation as in the C code.
    jk = 4  # init_jk[1]: terms of 2/π used at first
    jp = jk
    jx = nx - 1
    jv = max((e0 - 3) // 24, 0)  # (C's truncating division differs only below 0)
    q0 = e0 - 24 * (jv + 1)
    f = np.zeros(20)
    q = np.zeros(20)
    fq = np.zeros(20)
    iq = np.zeros(20, dtype=np.int64)

    # f[0..jx+jk] = ipio2[jv-jx..jv+jk]; q[i] = sum_j x[j] f[jx+i-j]
    j = jv - jx
    for i in range(jx + jk + 1):
        f[i] = 0.0 if j < 0 else float(_IPIO2[j])
        j += 1
    for i in range(jk + 1):
        fw = 0.0
        for j in range(jx + 1):
            fw += x[j] * f[jx + i - j]
        q[i] = fw

    jz = jk
    while True:  # "recompute:" in the C code
        # distill q[] into iq[] reversingly
        z = q[jz]
        i = 0
        for j in range(jz, 0, -1):
            fw = float(int(_TWON24 * z))
            iq[i] = int(z - _TWO24 * fw)
            z = q[j - 1] + fw
            i += 1
        # n: the integer part of z, mod 8
        z = z * _pow2(q0)
        z -= 8.0 * math.floor(z * 0.125)
        n = int(z)
        z -= float(n)
        ih = 0
        if q0 > 0:  # need iq[jz-1] to determine n
            i = iq[jz - 1] >> (24 - q0)
            n += i
            iq[jz - 1] -= i << (24 - q0)
            ih = iq[jz - 1] >> (23 - q0)
        elif q0 == 0:
            ih = iq[jz - 1] >> 23
        elif z >= 0.5:
            ih = 2
        if ih > 0:  # fraction >= 0.5: n + 1, fraction 1 - q
            n += 1
            carry = 0
            for i in range(jz):
                j = iq[i]
                if carry == 0:
                    if j != 0:
                        carry = 1
                        iq[i] = 0x1000000 - j
                else:
                    iq[i] = 0xFFFFFF - j
            if q0 == 1:  # rare case: chance is 1 in 12
                iq[jz - 1] &= 0x7FFFFF
            elif q0 == 2:
                iq[jz - 1] &= 0x3FFFFF
            if ih == 2:
                z = 1.0 - z
                if carry != 0:
                    z -= _pow2(q0)
        # recompute with more terms of 2/π if the fraction cancelled
        if z == 0.0:
            j = 0
            for i in range(jz - 1, jk - 1, -1):
                j |= iq[i]
            if j == 0:
                k = 1
                while iq[jk - k] == 0:
                    k += 1
                for i in range(jz + 1, jz + k + 1):
                    f[jx + i] = float(_IPIO2[jv + i])
                    fw = 0.0
                    for j in range(jx + 1):
                        fw += x[j] * f[jx + i - j]
                    q[i] = fw
                jz += k
                continue
        break

    # chop off zero terms, or break z into 24-bit chunks
    if z == 0.0:
        jz -= 1
        q0 -= 24
        while iq[jz] == 0:
            jz -= 1
            q0 -= 24
    else:
        z = z * _pow2(-q0)
        if z >= _TWO24:
            fw = float(int(_TWON24 * z))
            iq[jz] = int(z - _TWO24 * fw)
            jz += 1
            q0 += 24
            iq[jz] = int(fw)
        else:
            iq[jz] = int(z)

    # chunks to floating point, times π/2 chunk by chunk, then compressed into y0 + y1
    fw = _pow2(q0)
    for i in range(jz, -1, -1):
        q[i] = fw * float(iq[i])
        fw *= _TWON24
    for i in range(jz, -1, -1):
        fw = 0.0
        k = 0
        while k <= jp and k <= jz - i:
            fw += _PIO2[k] * q[i + k]
            k += 1
        fq[jz - i] = fw
    fw = 0.0
    for i in range(jz, -1, -1):
        fw += fq[i]
    y0 = fw if ih == 0 else -fw
    fw = fq[0] - fw
    for i in range(1, jz + 1):
        fw += fq[i]
    y1 = fw if ih == 0 else -fw
    return n & 7, y0, y1


@njit(cache=True, error_model="numpy")
def _rem_pio2_large(x):
    # e_rem_pio2.c, |x| >= 2^20 π/2 (finite): split |x| into three 24-bit chunks,
    # z = scalbn(|x|, -e0) with e0 = ilogb(x) - 23, and reduce with k_rem_pio2.
    b = _bits(x)
    hx = b >> 32
    ix = hx & 0x7FFFFFFF
    e0 = (ix >> 20) - 1046
    z = _words(ix - (e0 << 20), b & 0xFFFFFFFF)
    tx = np.empty(3)
    for i in range(2):
        tx[i] = float(int(z))
        z = (z - tx[i]) * _TWO24
    tx[2] = z
    nx = 3
    while tx[nx - 1] == 0.0:  # skip zero terms
        nx -= 1
    n, y0, y1 = _k_rem_pio2(tx, e0, nx)
    if hx < 0:
        return -n, -y0, -y1
    return n, y0, y1


@njit(**_KERNEL)
def _rem_pio2(x, ix):
    # e_rem_pio2.c for finite |x| > π/4 (ix: high word of |x|). The C code's shortcuts for
    # |x| < 9π/4 only save time; the medium path gives the same accuracy there.
    if ix < 0x413921FB:  # |x| ~< 2^20 π/2
        return _rem_pio2_medium(x, ix)
    return _rem_pio2_large(x)


# ---------------------------------------------------------------------------------------------
# sin, cos: s_sin.c, s_cos.c
# ---------------------------------------------------------------------------------------------


@njit(**_KERNEL)
def sin_(x):
    """Sine of a float64, the same bits on every CPU (fdlibm ``s_sin.c``; numba kernel).

    Parameters
    ----------
    x : float
        Angle in radians.

    Returns
    -------
    float
        ``sin(x)``; ``x`` itself for ``|x| < 2**-27`` (so ``sin(-0.0)`` is ``-0.0``), NaN for
        ±inf and NaN.

    Notes
    -----
    ``x`` is reduced to ``y0 + y1 = x - n π/2`` with ``|y0| <= π/4`` (fdlibm's
    ``e_rem_pio2.c``: the three-step Cody-Waite cascade for ``|x| < 2**20 π/2``, Payne-Hanek
    (``k_rem_pio2.c``) beyond), then ``sin(x)`` is ``±sin(y)`` or ``±cos(y)`` by ``n mod 4``,
    with degree-13 and degree-14 minimax polynomials (``k_sin.c``, ``k_cos.c``). Error below
    1 ulp (fdlibm); the largest measured against mpmath is 0.70 ulp. Callable from numba code;
    :func:`sin` is the array function.

    Examples
    --------
    >>> from formation import numerics
    >>> numerics.sin_(0.0), numerics.sin_(-0.0)
    (0.0, -0.0)
    >>> numerics.sin_(1.0)
    0.8414709848078965
    """
    ix = _hi(x) & 0x7FFFFFFF
    if ix <= 0x3FE921FB:  # |x| ~<= π/4
        if ix < 0x3E400000:  # |x| < 2^-27: sin(x) = x, rounded
            return x
        return _k_sin(x, 0.0, 0)
    if ix >= 0x7FF00000:  # sin(±inf) and sin(NaN) are NaN
        return _NAN
    n, y0, y1 = _rem_pio2(x, ix)
    m = n & 3
    if m == 0:
        return _k_sin(y0, y1, 1)
    if m == 1:
        return _k_cos(y0, y1)
    if m == 2:
        return -_k_sin(y0, y1, 1)
    return -_k_cos(y0, y1)


@njit(**_KERNEL)
def cos_(x):
    """Cosine of a float64, the same bits on every CPU (fdlibm ``s_cos.c``; numba kernel).

    Parameters
    ----------
    x : float
        Angle in radians.

    Returns
    -------
    float
        ``cos(x)``; 1.0 for ``|x| < 2**-27``, NaN for ±inf and NaN.

    Notes
    -----
    The reduction of :func:`sin_`, then ``±cos(y)`` or ``±sin(y)`` by ``n mod 4``. Error below
    1 ulp (fdlibm); the largest measured against mpmath is 0.69 ulp. :func:`cos` is the array
    function.

    Examples
    --------
    >>> from formation import numerics
    >>> numerics.cos_(0.0)
    1.0
    >>> numerics.cos_(1.0)
    0.5403023058681398
    """
    ix = _hi(x) & 0x7FFFFFFF
    if ix <= 0x3FE921FB:  # |x| ~<= π/4
        if ix < 0x3E400000:  # |x| < 2^-27: cos(x) = 1, rounded
            return 1.0
        return _k_cos(x, 0.0)
    if ix >= 0x7FF00000:  # cos(±inf) and cos(NaN) are NaN
        return _NAN
    n, y0, y1 = _rem_pio2(x, ix)
    m = n & 3
    if m == 0:
        return _k_cos(y0, y1)
    if m == 1:
        return -_k_sin(y0, y1, 1)
    if m == 2:
        return -_k_cos(y0, y1)
    return _k_sin(y0, y1, 1)


@njit(**_KERNEL)
def sincos_(x):
    """Sine and cosine of a float64 with one argument reduction (numba kernel).

    Parameters
    ----------
    x : float
        Angle in radians.

    Returns
    -------
    tuple of (float, float)
        ``(sin_(x), cos_(x))``, bit for bit.

    Notes
    -----
    :func:`sin_` and :func:`cos_` share the reduction ``x = n π/2 + y``; this does it once and
    evaluates both polynomials, so it costs little more than one of them.

    Examples
    --------
    >>> from formation import numerics
    >>> numerics.sincos_(0.0)
    (0.0, 1.0)
    >>> numerics.sincos_(1.0) == (numerics.sin_(1.0), numerics.cos_(1.0))
    True
    """
    ix = _hi(x) & 0x7FFFFFFF
    if ix <= 0x3FE921FB:
        if ix < 0x3E400000:
            return x, 1.0
        return _k_sin(x, 0.0, 0), _k_cos(x, 0.0)
    if ix >= 0x7FF00000:
        return _NAN, _NAN
    n, y0, y1 = _rem_pio2(x, ix)
    s = _k_sin(y0, y1, 1)
    c = _k_cos(y0, y1)
    m = n & 3
    if m == 0:
        return s, c
    if m == 1:
        return c, -s
    if m == 2:
        return -s, -c
    return -c, s


# ---------------------------------------------------------------------------------------------
# exp: e_exp.c
# ---------------------------------------------------------------------------------------------

_O_THRESHOLD = _dbl(0x40862E42, 0xFEFA39EF)  # 7.09782712893383973096e+02: above, overflow
_U_THRESHOLD = _dbl(0xC0874910, 0xD52D3051)  # -7.45133219101941108420e+02: below, underflow
_LN2HI = _dbl(0x3FE62E42, 0xFEE00000)  # 6.93147180369123816490e-01 (n LN2HI exact, |n| < 2^11)
_LN2LO = _dbl(0x3DEA39EF, 0x35793C76)  # 1.90821492927058770002e-10, ln 2 - LN2HI
_INVLN2 = _dbl(0x3FF71547, 0x652B82FE)  # 1.44269504088896338700e+00
_TWOM1000 = _dbl(0x01700000)  # 2^-1000
_TWO1023 = _dbl(0x7FE00000)  # 2^1023
# R(z) ~ 2 + P1 z + ... + P5 z^5, z = r^2, R(r^2) = r (e^r + 1) / (e^r - 1), |error| < 2^-59
_P1 = _dbl(0x3FC55555, 0x5555553E)  # 1.66666666666666019037e-01
_P2 = _dbl(0xBF66C16C, 0x16BEBD93)  # -2.77777777770155933842e-03
_P3 = _dbl(0x3F11566A, 0xAF25DE2C)  # 6.61375632143793436117e-05
_P4 = _dbl(0xBEBBBD41, 0xC5D26BF1)  # -1.65339022054652515390e-06
_P5 = _dbl(0x3E663769, 0x72BEA4D0)  # 4.13813679705723846039e-08


@njit(**_KERNEL)
def exp_(x):
    """Exponential of a float64, the same bits on every CPU (fdlibm ``e_exp.c``; numba kernel).

    Parameters
    ----------
    x : float
        Exponent.

    Returns
    -------
    float
        ``e**x``: inf above 709.78..., 0 below -745.13..., subnormal in between and
        -708.39...; ``exp(±0) == 1`` exactly, ``exp(-inf) == 0``, NaN for NaN.

    Notes
    -----
    ``x = k ln2 + r`` with ``|r| <= ln2 / 2`` (``ln2`` in two pieces, so ``r = hi - lo`` is
    good to about 85 bits), ``e**r = 1 + r + r c / (2 - c)`` with
    ``c = r - (P1 r^2 + ... + P5 r^10)`` (a degree-5 minimax fit of
    ``r (e^r + 1) / (e^r - 1)``, error below 2**-59), then scaled by ``2**k`` exactly (in two
    steps, ``2**(k + 1000) 2**-1000``, when the result is subnormal; one rounding there).
    Error below 1 ulp (fdlibm); the largest measured against mpmath is 0.79 ulp.
    :func:`exp` is the array function.

    Examples
    --------
    >>> from formation import numerics
    >>> numerics.exp_(0.0)
    1.0

    fdlibm's ``e`` is 0.67 ulp from the true value, one ulp above the float64 nearest to it
    (``np.exp(1.0)`` with glibc gives 2.718281828459045):

    >>> numerics.exp_(1.0)
    2.7182818284590455
    """
    hx = _hi(x)
    xsb = (hx >> 31) & 1  # sign bit of x
    hx &= 0x7FFFFFFF  # high word of |x|
    if hx >= 0x40862E42:  # |x| >= 709.78...
        if hx >= 0x7FF00000:
            if x != x:
                return _NAN
            return x if xsb == 0 else 0.0  # exp(+-inf) = {inf, 0}
        if x > _O_THRESHOLD:
            return _INF
        if x < _U_THRESHOLD:
            return 0.0
    # argument reduction: x = k ln2 + (hi - lo)
    hi = 0.0
    lo = 0.0
    k = 0
    if hx > 0x3FD62E42:  # |x| > ln2 / 2
        if hx < 0x3FF0A2B2:  # and |x| < 1.5 ln2
            if xsb == 0:
                hi = x - _LN2HI
                lo = _LN2LO
                k = 1
            else:
                hi = x + _LN2HI
                lo = -_LN2LO
                k = -1
        else:
            k = int(_INVLN2 * x + (0.5 if xsb == 0 else -0.5))  # C's (int): truncation
            t = float(k)
            hi = x - t * _LN2HI  # t LN2HI is exact here
            lo = t * _LN2LO
        x = hi - lo
    elif hx < 0x3E300000:  # |x| < 2^-28: e^x = 1 + x, rounded
        return 1.0 + x
    # x is now in the primary range
    t = x * x
    if k >= -1021:
        twopk = _pow2(k) if k <= 1023 else 0.0  # k == 1024 is scaled below
    else:
        twopk = _pow2(k + 1000)
    c = x - t * (_P1 + t * (_P2 + t * (_P3 + t * (_P4 + t * _P5))))
    if k == 0:
        return 1.0 - ((x * c) / (c - 2.0) - x)
    y = 1.0 - ((lo - (x * c) / (2.0 - c)) - hi)
    if k >= -1021:
        if k == 1024:
            return y * 2.0 * _TWO1023
        return y * twopk
    return y * twopk * _TWOM1000


# ---------------------------------------------------------------------------------------------
# log: e_log.c
# ---------------------------------------------------------------------------------------------

_LN2_HI = _dbl(0x3FE62E42, 0xFEE00000)  # 6.93147180369123816490e-01
_LN2_LO = _dbl(0x3DEA39EF, 0x35793C76)  # 1.90821492927058770002e-10
_TWO54 = _dbl(0x43500000)  # 2^54
# R(z) ~ Lg1 s^2 + ... + Lg7 s^14, log(1+f) = 2s + s R, s = f / (2 + f), |error| < 2^-58.45
_LG1 = _dbl(0x3FE55555, 0x55555593)  # 6.666666666666735130e-01
_LG2 = _dbl(0x3FD99999, 0x9997FA04)  # 3.999999999940941908e-01
_LG3 = _dbl(0x3FD24924, 0x94229359)  # 2.857142874366239149e-01
_LG4 = _dbl(0x3FCC71C5, 0x1D8E78AF)  # 2.222219843214978396e-01
_LG5 = _dbl(0x3FC74664, 0x96CB03DE)  # 1.818357216161805012e-01
_LG6 = _dbl(0x3FC39A09, 0xD078C69F)  # 1.531383769920937332e-01
_LG7 = _dbl(0x3FC2F112, 0xDF3E5244)  # 1.479819860511658591e-01


@njit(**_KERNEL)
def log_(x):
    """Natural logarithm of a float64, the same bits on every CPU (fdlibm ``e_log.c``).

    Parameters
    ----------
    x : float
        Argument.

    Returns
    -------
    float
        ``ln(x)``: ``-inf`` for ±0, NaN for ``x < 0`` (including -inf) and NaN, inf for inf;
        ``log(1) == 0`` exactly. Subnormal ``x`` are handled.

    Notes
    -----
    ``x = 2**k (1 + f)`` with ``sqrt(2)/2 < 1 + f < sqrt(2)`` (bit manipulation of the
    encoding; subnormals first scaled by 2**54), ``s = f / (2 + f)``,
    ``log(1 + f) = f - (f^2/2 - s (f^2/2 + R))`` with ``R`` a degree-14 minimax polynomial in
    ``s`` (error below 2**-58.45), plus ``k ln2`` in two pieces. Error below 1 ulp (fdlibm);
    the largest measured against mpmath is 0.74 ulp. Numba kernel; :func:`log` is the array
    function.

    Examples
    --------
    >>> from formation import numerics
    >>> numerics.log_(1.0)
    0.0
    >>> numerics.log_(10.0)
    2.302585092994046
    """
    b = _bits(x)
    hx = b >> 32
    k = 0
    if hx < 0x00100000:  # x < 2^-1022
        if ((hx & 0x7FFFFFFF) | (b & 0xFFFFFFFF)) == 0:  # log(+-0) = -inf
            return -_INF
        if hx < 0:  # log(-#) = NaN
            return _NAN
        k -= 54  # subnormal: scale up x
        x *= _TWO54
        hx = _hi(x)
    if hx >= 0x7FF00000:  # inf or NaN
        return x if x == x else _NAN
    k += (hx >> 20) - 1023
    hx &= 0x000FFFFF
    i = (hx + 0x95F64) & 0x100000
    x = _words(hx | (i ^ 0x3FF00000), _lo(x))  # normalize x or x/2
    k += i >> 20
    f = x - 1.0
    if (0x000FFFFF & (2 + hx)) < 3:  # -2^-20 <= f < 2^-20
        if f == 0.0:
            if k == 0:
                return 0.0
            dk = float(k)
            return dk * _LN2_HI + dk * _LN2_LO
        r = f * f * (0.5 - 0.33333333333333333 * f)
        if k == 0:
            return f - r
        dk = float(k)
        return dk * _LN2_HI - ((r - dk * _LN2_LO) - f)
    s = f / (2.0 + f)
    dk = float(k)
    z = s * s
    i = hx - 0x6147A
    w = z * z
    j = 0x6B851 - hx
    t1 = w * (_LG2 + w * (_LG4 + w * _LG6))
    t2 = z * (_LG1 + w * (_LG3 + w * (_LG5 + w * _LG7)))
    i |= j
    r = t2 + t1
    if i > 0:  # f not small: the more accurate form with hfsq = f^2/2
        hfsq = 0.5 * f * f
        if k == 0:
            return f - (hfsq - s * (hfsq + r))
        return dk * _LN2_HI - ((hfsq - (s * (hfsq + r) + dk * _LN2_LO)) - f)
    if k == 0:
        return f - s * (f - r)
    return dk * _LN2_HI - ((s * (f - r) - dk * _LN2_LO) - f)


# ---------------------------------------------------------------------------------------------
# atan, atan2: s_atan.c, e_atan2.c
# ---------------------------------------------------------------------------------------------

_ATANHI0 = _dbl(0x3FDDAC67, 0x0561BB4F)  # atan(0.5) hi, 4.63647609000806093515e-01
_ATANHI1 = _dbl(0x3FE921FB, 0x54442D18)  # atan(1.0) hi, 7.85398163397448278999e-01
_ATANHI2 = _dbl(0x3FEF730B, 0xD281F69B)  # atan(1.5) hi, 9.82793723247329054082e-01
_ATANHI3 = _dbl(0x3FF921FB, 0x54442D18)  # atan(inf) hi, 1.57079632679489655800e+00
_ATANLO0 = _dbl(0x3C7A2B7F, 0x222F65E2)  # atan(0.5) lo, 2.26987774529616870924e-17
_ATANLO1 = _dbl(0x3C81A626, 0x33145C07)  # atan(1.0) lo, 3.06161699786838301793e-17
_ATANLO2 = _dbl(0x3C700788, 0x7AF0CBBD)  # atan(1.5) lo, 1.39033110312309984516e-17
_ATANLO3 = _dbl(0x3C91A626, 0x33145C07)  # atan(inf) lo, 6.12323399573676603587e-17
# atan(t) ~ t - t^3 (aT0 + t^2 (aT1 + ... + t^2 aT10)) on [0, 7/16]
_AT0 = _dbl(0x3FD55555, 0x5555550D)  # 3.33333333333329318027e-01
_AT1 = _dbl(0xBFC99999, 0x9998EBC4)  # -1.99999999998764832476e-01
_AT2 = _dbl(0x3FC24924, 0x920083FF)  # 1.42857142725034663711e-01
_AT3 = _dbl(0xBFBC71C6, 0xFE231671)  # -1.11111104054623557880e-01
_AT4 = _dbl(0x3FB745CD, 0xC54C206E)  # 9.09088713343650656196e-02
_AT5 = _dbl(0xBFB3B0F2, 0xAF749A6D)  # -7.69187620504482999495e-02
_AT6 = _dbl(0x3FB10D66, 0xA0D03D51)  # 6.66107313738753120669e-02
_AT7 = _dbl(0xBFADDE2D, 0x52DEFD9A)  # -5.83357013379057348645e-02
_AT8 = _dbl(0x3FA97B4B, 0x24760DEB)  # 4.97687799461593236017e-02
_AT9 = _dbl(0xBFA2B444, 0x2C6A6C2F)  # -3.65315727442169155270e-02
_AT10 = _dbl(0x3F90AD3A, 0xE322DA11)  # 1.62858201153657823623e-02


@njit(**_KERNEL)
def _atan_parts(x):
    # s_atan.c for 0 <= x < 2^66: (a, b) with atan(x) = a - b, fdlibm's result being that
    # difference rounded. atan(x) = atan(c) + atan((x - c) / (1 + c x)), c in {0, 1/2, 1,
    # 3/2, inf} by the interval of x (atan(c) = hi + lo), then for |t| <= 7/16
    # atan(t) = t - t^3 (aT0 + t^2 aT1 + ... + t^20 aT10).
    ix = _hi(x)
    if ix < 0x3FDC0000:  # x < 0.4375
        ident = -1
        ahi = 0.0
        alo = 0.0
    elif ix < 0x3FE60000:  # 7/16 <= x < 11/16
        ident = 0
        ahi = _ATANHI0
        alo = _ATANLO0
        x = (2.0 * x - 1.0) / (2.0 + x)
    elif ix < 0x3FF30000:  # 11/16 <= x < 19/16
        ident = 1
        ahi = _ATANHI1
        alo = _ATANLO1
        x = (x - 1.0) / (x + 1.0)
    elif ix < 0x40038000:  # 19/16 <= x < 2.4375
        ident = 2
        ahi = _ATANHI2
        alo = _ATANLO2
        x = (x - 1.5) / (1.0 + 1.5 * x)
    else:  # 2.4375 <= x < 2^66
        ident = 3
        ahi = _ATANHI3
        alo = _ATANLO3
        x = -1.0 / x
    # the sum from i = 0 to 10 of aT[i] z^(i+1), in odd and even parts
    z = x * x
    w = z * z
    s1 = z * (_AT0 + w * (_AT2 + w * (_AT4 + w * (_AT6 + w * (_AT8 + w * _AT10)))))
    s2 = w * (_AT1 + w * (_AT3 + w * (_AT5 + w * (_AT7 + w * _AT9))))
    if ident < 0:
        return x, x * (s1 + s2)
    return ahi, (x * (s1 + s2) - alo) - x


@njit(**_KERNEL)
def atan_(x):
    """Arc tangent of a float64, the same bits on every CPU (fdlibm ``s_atan.c``).

    Parameters
    ----------
    x : float
        Argument.

    Returns
    -------
    float
        ``atan(x)`` in ``[-π/2, π/2]``; ``x`` itself for ``|x| < 2**-29`` (signed zeros kept),
        ``±π/2`` for ``|x| >= 2**66`` and ±inf, NaN for NaN.

    Notes
    -----
    ``atan(-x) = -atan(x)``; ``|x|`` is reduced to ``|t| <= 7/16`` by
    ``atan(x) = atan(c) + atan((x - c) / (1 + c x))`` with ``c`` in {0, 1/2, 1, 3/2, inf}
    (``atan(c)`` in two pieces), then ``atan(t) = t - t^3 (a0 + t^2 a1 + ... + t^20 a10)``.
    Error below 1 ulp (fdlibm); the largest measured against mpmath is 0.71 ulp. Numba
    kernel; :func:`arctan` is the array function.

    Examples
    --------
    >>> from formation import numerics
    >>> numerics.atan_(0.0), numerics.atan_(-0.0)
    (0.0, -0.0)
    >>> numerics.atan_(1.0)
    0.7853981633974483
    """
    hx = _hi(x)
    ix = hx & 0x7FFFFFFF
    if ix >= 0x44100000:  # |x| >= 2^66
        if x != x:
            return _NAN
        if hx > 0:
            return _ATANHI3 + _ATANLO3
        return -_ATANHI3 - _ATANLO3
    if ix < 0x3E200000:  # |x| < 2^-29: atan(x) = x, rounded
        return x
    # (fdlibm evaluates |x| < 7/16 with the sign of x: the same bits, the polynomial is odd)
    a, b = _atan_parts(abs(x))
    z = a - b
    return -z if hx < 0 else z


# ---------------------------------------------------------------------------------------------
# Error-free transformations (Dekker 1971; no FMA): a b = p + e and a + b = s + e exactly.
# ---------------------------------------------------------------------------------------------

_SPLIT = 134217729.0  # 2^27 + 1 (Veltkamp's splitter)


@njit(**_KERNEL)
def _two_prod(a, b):
    # p = fl(a b), e = a b - p exactly, for |a|, |b| < 2^995 and |a b| > 2^-969.
    p = a * b
    c = _SPLIT * a
    ah = c - (c - a)
    al = a - ah
    c = _SPLIT * b
    bh = c - (c - b)
    bl = b - bh
    e = (((ah * bh - p) + ah * bl) + al * bh) + al * bl
    return p, e


@njit(**_KERNEL)
def _fast_two_sum(a, b):
    # s = fl(a + b), e = a + b - s exactly, for |a| >= |b| (or a == 0).
    s = a + b
    return s, b - (s - a)


_PI_O_4 = _dbl(0x3FE921FB, 0x54442D18)  # 7.8539816339744827900E-01
_PI_O_2 = _dbl(0x3FF921FB, 0x54442D18)  # 1.5707963267948965580E+00
_PI = _dbl(0x400921FB, 0x54442D18)  # 3.1415926535897931160E+00
_PI_LO = _dbl(0x3CA1A626, 0x33145C07)  # 1.2246467991473531772E-16, π - PI
_TWO600 = _dbl(0x65700000)  # 2^600
_TWOM600 = _dbl(0x1A700000)  # 2^-600


@njit(**_KERNEL)
def atan2_(y, x):
    """Arc tangent of ``y / x`` in the right quadrant, the same bits on every CPU (numba).

    Parameters
    ----------
    y : float
        Ordinate.
    x : float
        Abscissa.

    Returns
    -------
    float
        The angle of the point ``(x, y)`` in ``[-π, π]``, with the special cases of C99 and
        fdlibm ``e_atan2.c``: ``atan2(±0, +0) = ±0``, ``atan2(±0, -0) = ±π``,
        ``atan2(±0, x<0) = ±π``, ``atan2(±y, 0) = ±π/2``, ``atan2(±y, +inf) = ±0``,
        ``atan2(±y, -inf) = ±π``, ``atan2(±inf, ±inf) = ±π/4, ±3π/4``,
        ``atan2(±inf, x) = ±π/2``, NaN if either is NaN.

    Notes
    -----
    fdlibm's ``e_atan2.c``: ``atan2(y, x) = ±atan(|y / x|)`` for ``x > 0`` and
    ``±(π - atan(|y / x|))`` for ``x < 0``, ``±π/2`` when ``|y / x| > 2**60`` and ``±π`` when
    ``0 > y / x > -2**-60``, and ``atan(y)`` for ``x == 1``. fdlibm rounds ``t = |y / x|``,
    ``atan(t)`` and ``π - atan(t)`` separately, up to 1.1 ulp in all; here the three are
    joined in one rounding: the remainder ``|y| - t |x|`` (exact, with Dekker's product on
    arguments scaled by 2**±600 when needed) gives ``dt = |y / x| - t``, fdlibm's last
    operation of :func:`atan_` is kept as a sum of two floats, and
    ``atan(t + dt) = atan(t) + dt / (1 + t**2)`` and ``π = PI + PI_LO`` are added to it with
    error-free sums. The largest error measured against mpmath is 0.67 ulp. Numba kernel;
    :func:`arctan2` is the array function.

    Examples
    --------
    >>> from formation import numerics
    >>> numerics.atan2_(0.0, -1.0)
    3.141592653589793
    >>> numerics.atan2_(1.0, 1.0)
    0.7853981633974483
    """
    if x != x or y != y:
        return _NAN
    if x == 1.0:
        return atan_(y)
    hx = _hi(x)
    hy = _hi(y)
    ix = hx & 0x7FFFFFFF
    iy = hy & 0x7FFFFFFF
    m = ((hy >> 31) & 1) | ((hx >> 30) & 2)  # 2 sign(x) + sign(y)
    if y == 0.0:
        if m <= 1:  # atan2(+-0, +anything) = +-0
            return y
        if m == 2:  # atan2(+0, -anything) = π
            return _PI
        return -_PI  # atan2(-0, -anything) = -π
    if x == 0.0:
        return -_PI_O_2 if hy < 0 else _PI_O_2
    if ix == 0x7FF00000:  # x is ±inf
        if iy == 0x7FF00000:
            if m == 0:
                return _PI_O_4  # atan2(+inf, +inf)
            if m == 1:
                return -_PI_O_4  # atan2(-inf, +inf)
            if m == 2:
                return 3.0 * _PI_O_4  # atan2(+inf, -inf)
            return -3.0 * _PI_O_4  # atan2(-inf, -inf)
        if m == 0:
            return 0.0  # atan2(+..., +inf)
        if m == 1:
            return -0.0  # atan2(-..., +inf)
        if m == 2:
            return _PI  # atan2(+..., -inf)
        return -_PI  # atan2(-..., -inf)
    if iy == 0x7FF00000:  # y is ±inf
        return -_PI_O_2 if hy < 0 else _PI_O_2
    k = (iy - ix) >> 20  # about the exponent of |y / x|
    if k > 60:  # |y / x| > 2^60: ±π/2
        z = _PI_O_2 + 0.5 * _PI_LO
        return -z if m & 1 else z
    if k < -60:
        if hx < 0:  # 0 > |y| / x > -2^-60: ±π
            z = _PI + _PI_LO
            return -z if m & 1 else z
        z = atan_(abs(y / x))  # atan(t) = t here: the quotient is the only rounding
        return -z if m & 1 else z
    # t + dt = |y / x|, with dt from the exact remainder |y| - t |x| (scaled out of the
    # range where the error-free product would overflow or underflow)
    ax = abs(x)
    ay = abs(y)
    if ix > 0x5F300000 or iy > 0x5F300000:  # above 2^500
        ax *= _TWOM600
        ay *= _TWOM600
    elif ix < 0x20B00000 or iy < 0x20B00000:  # below 2^-500 (subnormals too)
        ax *= _TWO600
        ay *= _TWO600
    t = ay / ax
    p, e = _two_prod(t, ax)
    dt = ((ay - p) - e) / ax  # ay - p is exact (Sterbenz), and so is the sum
    # atan(t + dt) = (a - b) + dt / (1 + t^2): a - b in two pieces, then one rounding
    a, b = _atan_parts(t)
    zh, zl = _fast_two_sum(a, -b)
    zl += dt / (1.0 + t * t)
    if m <= 1:  # x > 0: ±atan(t + dt)
        z = zh + zl
        return -z if m == 1 else z
    # x < 0: ±(π - atan(t + dt)), π = PI + PI_LO
    sh, sl = _fast_two_sum(_PI, -zh)
    z = sh + (sl + (_PI_LO - zl))
    return -z if m == 3 else z


# ---------------------------------------------------------------------------------------------
# hypot: e_hypot.c
# ---------------------------------------------------------------------------------------------

_TWO1022 = _dbl(0x7FD00000)  # 2^1022


@njit(**_KERNEL)
def hypot_(x, y):
    """``sqrt(x**2 + y**2)`` without overflow, the same bits on every CPU (fdlibm ``e_hypot.c``).

    Parameters
    ----------
    x, y : float
        Legs.

    Returns
    -------
    float
        The hypotenuse: inf if either is ±inf (even if the other is NaN), else NaN if either
        is NaN; ``|x|`` when ``y`` is ±0 (and the other way round); finite for all finite
        arguments whose result is below the float64 maximum.

    Notes
    -----
    With ``a >= b >= 0`` the magnitudes, both are first scaled by an exact power of two when
    ``a > 2**500`` or ``b < 2**-500`` (``a + b`` directly when ``a / b > 2**60``), then
    ``a**2 + b**2`` is evaluated with ``a`` (or ``2a`` and ``b``) split in high and low halves
    so that its error stays below ``sqrt(2)/2`` ulp, and the correctly rounded ``sqrt`` leaves
    an error below 1 ulp. One change from the C code: after scaling a subnormal ``b`` by
    ``2**1022``, the high words of ``a`` and ``b`` are read again (fdlibm splits with the
    unscaled ones there, which costs accuracy). The largest error measured against mpmath is
    0.82 ulp. Numba kernel; :func:`hypot` is the array function.

    Examples
    --------
    >>> from formation import numerics
    >>> numerics.hypot_(3.0, 4.0)
    5.0
    >>> numerics.hypot_(1e300, 1e300)
    1.4142135623730952e+300
    """
    a = abs(x)
    b = abs(y)
    if a == _INF or b == _INF:
        return _INF
    if a != a or b != b:
        return _NAN
    ha = _hi(a)
    hb = _hi(b)
    if hb > ha:  # a >= b
        a, b = b, a
        ha, hb = hb, ha
    if (ha - hb) > 0x3C00000:  # a / b > 2^60
        return a + b
    k = 0
    if ha > 0x5F300000:  # a > 2^500: scale a and b by 2^-600
        ha -= 0x25800000
        hb -= 0x25800000
        k += 600
        a = _words(ha, _lo(a))
        b = _words(hb, _lo(b))
    if hb < 0x20B00000:  # b < 2^-500
        if hb <= 0x000FFFFF:  # subnormal b or 0
            if b == 0.0:
                return a
            b *= _TWO1022
            a *= _TWO1022
            k -= 1022
            ha = _hi(a)  # (not in the C code, see Notes)
            hb = _hi(b)
        else:  # scale a and b by 2^600
            ha += 0x25800000
            hb += 0x25800000
            k -= 600
            a = _words(ha, _lo(a))
            b = _words(hb, _lo(b))
    # medium size a and b
    w = a - b
    if w > b:  # a > 2b: x1 x1 + (y y + (x2 (x + x1))), x1 = a with its low word cleared
        t1 = _words(ha, 0)
        t2 = a - t1
        w = math.sqrt(t1 * t1 - (b * (-b) - t2 * (a + t1)))
    else:  # t1 y1 + ((x - y)^2 + (t1 y2 + t2 y)), t1 = 2a and y1 = b, low words cleared
        a = a + a
        y1 = _words(hb, 0)
        y2 = b - y1
        t1 = _words(ha + 0x00100000, 0)
        t2 = a - t1
        w = math.sqrt(t1 * y1 - (w * (-w) - (t1 * y2 + t2 * b)))
    if k != 0:
        return _pow2(k) * w
    return w


# ---------------------------------------------------------------------------------------------
# The array functions
# ---------------------------------------------------------------------------------------------

# numba's vectorize builds each ufunc's wrapper anew in every process (about 0.3 s each, so
# 2.5 s for eight at import); cached njit loops load in milliseconds on first use and a thin
# Python wrapper gives numpy's calling conventions (broadcasting, ``out=``, scalars) for about
# 1 µs a call. Numba code calls the scalar kernels instead.


@njit(cache=True, error_model="numpy")
def _sin_loop(x, out):
    for i in range(x.size):
        out[i] = sin_(x[i])


@njit(cache=True, error_model="numpy")
def _cos_loop(x, out):
    for i in range(x.size):
        out[i] = cos_(x[i])


@njit(cache=True, error_model="numpy")
def _exp_loop(x, out):
    for i in range(x.size):
        out[i] = exp_(x[i])


@njit(cache=True, error_model="numpy")
def _log_loop(x, out):
    for i in range(x.size):
        out[i] = log_(x[i])


@njit(cache=True, error_model="numpy")
def _atan_loop(x, out):
    for i in range(x.size):
        out[i] = atan_(x[i])


@njit(cache=True, error_model="numpy")
def _sinc_loop(x, out):
    for i in range(x.size):
        out[i] = _sinc(x[i])


@njit(cache=True, error_model="numpy")
def _atan2_loop(y, x, out):
    for i in range(x.size):
        out[i] = atan2_(y[i], x[i])


@njit(cache=True, error_model="numpy")
def _hypot_loop(x, y, out):
    for i in range(x.size):
        out[i] = hypot_(x[i], y[i])


def _result(out, shape):
    """The output array: a new one, or ``out`` checked (float64, the broadcast shape)."""
    if out is None:
        return np.empty(shape)
    if not (isinstance(out, np.ndarray) and out.dtype == np.float64 and out.shape == shape):
        got = (out.dtype, out.shape) if isinstance(out, np.ndarray) else type(out).__name__
        raise ValueError(f"`out` must be a float64 array of shape {shape}, got {got}")
    return out


def _apply(loop, args, out):
    """Run a 1-D loop over float64 ``args`` broadcast together; numpy's conventions."""
    arrays = [np.asarray(a, dtype=np.float64) for a in args]
    if len(arrays) > 1:
        arrays = np.broadcast_arrays(*arrays)
    shape = arrays[0].shape
    res = _result(out, shape)
    flat = [np.ascontiguousarray(a).reshape(-1) for a in arrays]
    if res.flags.c_contiguous:
        loop(*flat, res.reshape(-1))
    else:
        tmp = np.empty(res.size)
        loop(*flat, tmp)
        res[...] = tmp.reshape(shape)
    if out is None and res.ndim == 0:
        return res[()]
    return res


def sin(x, out=None):
    """Sine, elementwise, the same bits on every CPU.

    Parameters
    ----------
    x : array_like
        Angles in radians, any shape; cast to float64.
    out : ndarray, optional
        A float64 array of the result's shape to write the result into (returned).

    Returns
    -------
    ndarray or numpy.float64
        ``sin(x)``, the shape of ``x`` (a numpy float64 scalar for a scalar); broadcasting
        and ``out=`` work as for ``np.sin``.

    Notes
    -----
    :func:`sin_` elementwise: fdlibm's algorithm, error below 1 ulp (0.70 ulp measured
    against mpmath); identical to glibc's ``np.sin`` for 97 % of angles on [-4π, 4π], 1 ulp
    from it for the others.

    Examples
    --------
    >>> from formation import numerics
    >>> float(numerics.sin(0.0))
    0.0
    >>> numerics.sin([0.0, 1.0])
    array([0.        , 0.84147098])
    """
    return _apply(_sin_loop, (x,), out)


def cos(x, out=None):
    """Cosine, elementwise, the same bits on every CPU.

    Parameters
    ----------
    x : array_like
        Angles in radians, any shape; cast to float64.
    out : ndarray, optional
        A float64 array of the result's shape to write the result into (returned).

    Returns
    -------
    ndarray or numpy.float64
        ``cos(x)``, the shape of ``x`` (a numpy float64 scalar for a scalar).

    Notes
    -----
    :func:`cos_` elementwise: error below 1 ulp (0.69 ulp measured against mpmath).

    Examples
    --------
    >>> from formation import numerics
    >>> float(numerics.cos(0.0))
    1.0
    >>> numerics.cos([0.0, 1.0])
    array([1.        , 0.54030231])
    """
    return _apply(_cos_loop, (x,), out)


def exp(x, out=None):
    """Exponential, elementwise, the same bits on every CPU.

    Parameters
    ----------
    x : array_like
        Exponents, any shape; cast to float64.
    out : ndarray, optional
        A float64 array of the result's shape to write the result into (returned).

    Returns
    -------
    ndarray or numpy.float64
        ``e**x``, the shape of ``x`` (a numpy float64 scalar for a scalar).

    Notes
    -----
    :func:`exp_` elementwise: error below 1 ulp (0.79 ulp measured against mpmath); overflow
    gives inf, underflow subnormals then 0.

    Examples
    --------
    >>> from formation import numerics
    >>> float(numerics.exp(0.0))
    1.0
    >>> numerics.exp([0.0, -np.inf, np.inf])
    array([ 1.,  0., inf])
    """
    return _apply(_exp_loop, (x,), out)


def log(x, out=None):
    """Natural logarithm, elementwise, the same bits on every CPU.

    Parameters
    ----------
    x : array_like
        Arguments, any shape; cast to float64.
    out : ndarray, optional
        A float64 array of the result's shape to write the result into (returned).

    Returns
    -------
    ndarray or numpy.float64
        ``ln(x)``, the shape of ``x`` (a numpy float64 scalar for a scalar): ``-inf`` at 0,
        NaN below 0.

    Notes
    -----
    :func:`log_` elementwise: error below 1 ulp (0.74 ulp measured against mpmath). Unlike
    ``np.log`` it raises no floating-point warning for 0 or negative arguments.

    Examples
    --------
    >>> from formation import numerics
    >>> float(numerics.log(1.0))
    0.0
    >>> numerics.log([np.e, 0.0])
    array([  1., -inf])
    """
    return _apply(_log_loop, (x,), out)


def arctan(x, out=None):
    """Arc tangent, elementwise, the same bits on every CPU.

    Parameters
    ----------
    x : array_like
        Arguments, any shape; cast to float64.
    out : ndarray, optional
        A float64 array of the result's shape to write the result into (returned).

    Returns
    -------
    ndarray or numpy.float64
        ``atan(x)`` in ``[-π/2, π/2]``, the shape of ``x``.

    Notes
    -----
    :func:`atan_` elementwise: error below 1 ulp (0.71 ulp measured against mpmath).

    Examples
    --------
    >>> from formation import numerics
    >>> float(numerics.arctan(1.0))
    0.7853981633974483
    >>> numerics.arctan([-np.inf, 0.0, np.inf])
    array([-1.57079633,  0.        ,  1.57079633])
    """
    return _apply(_atan_loop, (x,), out)


def arctan2(y, x, out=None):
    """Arc tangent of ``y / x`` in the right quadrant, elementwise, the same bits on every CPU.

    Parameters
    ----------
    y, x : array_like
        Ordinates and abscissae, broadcast together; cast to float64.
    out : ndarray, optional
        A float64 array of the result's shape to write the result into (returned).

    Returns
    -------
    ndarray or numpy.float64
        Angles in ``[-π, π]``, the broadcast shape (a numpy float64 scalar for scalars).

    Notes
    -----
    :func:`atan2_` elementwise, with the special cases of ``np.arctan2`` (signed zeros,
    infinities): error below 1 ulp (0.67 ulp measured against mpmath).

    Examples
    --------
    >>> from formation import numerics
    >>> float(numerics.arctan2(0.0, -1.0))
    3.141592653589793
    >>> numerics.arctan2([1.0, -1.0], 0.0)
    array([ 1.57079633, -1.57079633])
    """
    return _apply(
        _atan2_loop,
        (
            y,
            x,
        ),
        out,
    )


def hypot(x, y, out=None):
    """``sqrt(x**2 + y**2)`` without overflow, elementwise, the same bits on every CPU.

    Parameters
    ----------
    x, y : array_like
        Legs, broadcast together; cast to float64.
    out : ndarray, optional
        A float64 array of the result's shape to write the result into (returned).

    Returns
    -------
    ndarray or numpy.float64
        Hypotenuses, the broadcast shape (a numpy float64 scalar for scalars).

    Notes
    -----
    :func:`hypot_` elementwise: error below 1 ulp (0.82 ulp measured against mpmath); inf if
    either leg is infinite, even when the other is NaN.

    Examples
    --------
    >>> from formation import numerics
    >>> float(numerics.hypot(3.0, 4.0))
    5.0
    >>> numerics.hypot([3.0, 5.0], [4.0, 12.0])
    array([ 5., 13.])
    """
    return _apply(
        _hypot_loop,
        (
            x,
            y,
        ),
        out,
    )


def sinc(x, out=None):
    """Normalised sinc, ``sin(π x) / (π x)``, elementwise, the same bits on every CPU.

    Parameters
    ----------
    x : array_like
        Arguments, any shape; cast to float64.
    out : ndarray, optional
        A float64 array of the result's shape to write the result into (returned).

    Returns
    -------
    ndarray or numpy.float64
        ``sinc(x)`` (1 at 0), the shape of ``x``.

    Notes
    -----
    ``np.sinc``'s formula step by step: ``y = π (x if x != 0 else 1e-20)``, then
    ``sin_(y) / y``. Its relative error grows near the nonzero integers, where ``π x`` is
    rounded before the sine (as in numpy).

    Examples
    --------
    >>> from formation import numerics
    >>> float(numerics.sinc(0.0))
    1.0
    >>> float(numerics.sinc(0.5))
    0.6366197723675814
    """
    return _apply(_sinc_loop, (x,), out)


@njit(**_KERNEL)
def _sinc(x):
    y = _PI * (x if x != 0.0 else 1e-20)
    s = sin_(y) / y
    return s if s == s else _NAN


# ---------------------------------------------------------------------------------------------
# Normal variates from uniforms
# ---------------------------------------------------------------------------------------------

_TWO_PI = 2.0 * _PI  # 6.283185307179586, exact doubling of the float64 π


@njit(cache=True, error_model="numpy")
def _box_muller(u):
    # u: (m, 2) uniforms in [0, 1). Returns 2m normals, pair i at 2i and 2i + 1:
    # r = sqrt(-2 ln(1 - u1)), (z0, z1) = r (cos 2π u2, sin 2π u2).
    m = u.shape[0]
    out = np.empty(2 * m)
    for i in range(m):
        r = math.sqrt(-2.0 * log_(1.0 - u[i, 0]))  # 1 - u1 is exact and in (0, 1]
        s, c = sincos_(_TWO_PI * u[i, 1])
        out[2 * i] = r * c
        out[2 * i + 1] = r * s
    return out


def _shape(size):
    if size is None:
        return ()
    shape = (int(size),) if np.ndim(size) == 0 else tuple(int(n) for n in size)
    if any(n < 0 for n in shape):
        raise ValueError(f"negative dimensions are not allowed: size={size!r}")
    return shape


def standard_normal(rng, size=None):
    """Standard normal draws that are the same bits on every CPU (Box-Muller).

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of the uniforms; advanced by ``ceil(n / 2)`` pairs of ``rng.random``.
    size : int or tuple of int, optional
        Output shape (``n`` values in all); None (the default) draws one value.

    Returns
    -------
    ndarray of shape ``size``, or numpy.float64
        Independent N(0, 1) draws; a numpy float64 scalar when ``size`` is None.

    Notes
    -----
    ``numpy.random.Generator.standard_normal`` is not used: its ziggurat calls the C
    library's ``exp`` in the wedge test and ``log1p`` in the tail, so a last-bit difference
    of libm between CPUs can flip an accept/reject decision, and that changes the number of
    uniforms consumed and so every later draw, not one value. Here, ``m = ceil(n / 2)``
    pairs ``(u1, u2) = rng.random((m, 2))`` (exact bit manipulations of the generator's
    integers) give, by Box-Muller,

        z0 = sqrt(-2 ln(1 - u1)) cos(2π u2),  z1 = sqrt(-2 ln(1 - u1)) sin(2π u2),

    with :func:`log_` and :func:`sincos_` (``1 - u1`` is in (0, 1], so the logarithm is
    finite); ``z0, z1`` of pair ``i`` go to positions ``2i, 2i + 1`` of the flattened
    output and the last ``z1`` is dropped when ``n`` is odd. The draws differ from numpy's
    (another algorithm) but have the same distribution; tails reach about 8.6 (u1 is a
    multiple of 2**-53).

    Examples
    --------
    >>> from formation import numerics
    >>> z = numerics.standard_normal(np.random.default_rng(0), (2, 3))
    >>> z.shape
    (2, 3)
    >>> bool(np.array_equal(z, numerics.standard_normal(np.random.default_rng(0), (2, 3))))
    True
    """
    shape = _shape(size)
    n = math.prod(shape)
    u = rng.random(((n + 1) // 2, 2))
    z = _box_muller(u)[:n].reshape(shape)
    return z[()] if size is None else z


def normal(rng, loc=0.0, scale=1.0, size=None):
    """Normal draws ``loc + scale z`` that are the same bits on every CPU.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of the uniforms (see :func:`standard_normal`).
    loc : float or array_like, optional
        Means; broadcast against ``scale`` and ``size``.
    scale : float or array_like, optional
        Standard deviations, ``>= 0``.
    size : int or tuple of int, optional
        Output shape; None (the default) uses the broadcast shape of ``loc`` and ``scale``.

    Returns
    -------
    ndarray or numpy.float64
        Draws of shape ``size`` (or of the broadcast shape); a numpy float64 scalar when that
        shape is ``()``.

    Raises
    ------
    ValueError
        If a ``scale`` is negative, or ``loc`` and ``scale`` do not broadcast to ``size``.

    Notes
    -----
    ``loc + scale * standard_normal(rng, shape)``: one multiplication and one addition per
    draw, each correctly rounded (numpy does not fuse them).

    Examples
    --------
    >>> from formation import numerics
    >>> x = numerics.normal(np.random.default_rng(0), loc=[0.0, 10.0], scale=0.0)
    >>> x
    array([ 0., 10.])
    """
    loc = np.asarray(loc, dtype=np.float64)
    scale = np.asarray(scale, dtype=np.float64)
    if np.any(scale < 0):
        raise ValueError("scale < 0")
    if size is None:
        shape = np.broadcast_shapes(loc.shape, scale.shape)
    else:
        shape = _shape(size)
        if np.broadcast_shapes(shape, loc.shape, scale.shape) != shape:
            raise ValueError(
                f"loc {loc.shape} and scale {scale.shape} do not broadcast to size {shape}"
            )
    z = standard_normal(rng, shape)
    out = loc + scale * z
    return out[()] if out.ndim == 0 else out


# --- products summed in a fixed order ------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _matmul_rows(a, b, out):
    # out[i, c] = a[i, 0] b[0, c] + a[i, 1] b[1, c] + ... in that order, one rounding per
    # operation; the innermost loop runs over c, so LLVM vectorises it without reordering.
    m, k = a.shape
    n = b.shape[1]
    for i in range(m):
        for c in range(n):
            out[i, c] = a[i, 0] * b[0, c]
        for j in range(1, k):
            aij = a[i, j]
            for c in range(n):
                out[i, c] += aij * b[j, c]


def matmul(a, b):
    """Multiply ``a (..., k)`` by a matrix ``b (k, n)``, the products summed in index order.

    Parameters
    ----------
    a : (..., k) array_like
        Rows, any leading axes; ``k >= 1``.
    b : (k, n) array_like
        The matrix.

    Returns
    -------
    ndarray, shape (..., n)
        ``out[..., c] = (...((a[..., 0] b[0, c] + a[..., 1] b[1, c]) + a[..., 2] b[2, c]) ...)``.

    Raises
    ------
    ValueError
        If the shapes do not fit.

    Notes
    -----
    ``a @ b`` goes to BLAS, whose kernels (chosen by CPU) order and fuse the products
    differently, and on some CPUs differently for different numbers of rows: the same row
    then gives other bits in another batch. Here every element is one fixed sequence of
    IEEE multiplications and additions (no fused multiply-add), so the result is the same on
    every CPU and for every batch. :func:`matmul_reference` is the same sum in numpy, the
    oracle this kernel is tested against bit for bit.

    Examples
    --------
    >>> matmul([[1.0, 2.0], [3.0, 4.0]], [[1.0, 0.0], [0.0, 1.0]]).tolist()
    [[1.0, 2.0], [3.0, 4.0]]
    """
    a, b = _matmul_operands(a, b)
    rows = np.ascontiguousarray(a.reshape(-1, a.shape[-1]))
    out = np.empty((rows.shape[0], b.shape[1]))
    if rows.shape[0]:
        _matmul_rows(rows, np.ascontiguousarray(b), out)
    return out.reshape(*a.shape[:-1], b.shape[1])


def matmul_reference(a, b):
    """:func:`matmul` in numpy: the same products and sums, in the same order (the oracle)."""
    a, b = _matmul_operands(a, b)
    out = a[..., 0, None] * b[0]
    for j in range(1, b.shape[0]):
        out += a[..., j, None] * b[j]
    return out


def _matmul_operands(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if b.ndim != 2 or a.ndim < 1 or a.shape[-1] != b.shape[0] or b.shape[0] < 1:
        raise ValueError(
            f"`a` (..., k) and `b` (k, n) must fit with k >= 1, got shapes {a.shape} and {b.shape}"
        )
    return a, b
