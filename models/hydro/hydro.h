/* SPDX-License-Identifier: MIT */
/*
 * VSPM hydrodynamics (models.md section 6). This first part: the resistive
 * force integrals of one element.
 *
 * Along an element of length l the water's normal velocity relative to it is
 * linear in the distance beta from the element's start, x(beta) = a + b beta,
 * and the force per unit length is -C_n rho h |x| x. The element's force and
 * its generalised force need
 *
 *   I0 = integral_0^l x|x| dbeta,    I1 = integral_0^l beta x|x| dbeta.
 *
 * Where x keeps its sign the integrand is a polynomial of degree 3 and
 * 3-point Gauss-Legendre is exact; where it changes sign inside the element
 * the closed forms G0 = (u^2|u| - a^2|a|)/(3b) and
 * G1 = ((u^3|u| - a^3|a|)/4 - a (u^2|u| - a^2|a|)/3)/b^2, u = a + b l, are used.
 *
 * [rt]: no allocation, no I/O.
 */
#ifndef HYDRO_H
#define HYDRO_H

struct hydro_integrals {
	double i0; /* integral of x|x|, (m/s)^2 m */
	double i1; /* integral of beta x|x|, (m/s)^2 m^2 */
};

/* The two integrals over [0, @l_m] of x = @a_mps + @b_per_s * beta. */
void hydro_element_integrals(double a_mps, double b_per_s, double l_m, struct hydro_integrals *out);

#endif /* HYDRO_H */
