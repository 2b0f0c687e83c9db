/**
 * @file ctl_config.h
 * @brief Compile-time sizes and portability guards of the firmware control core.
 *
 * Every array in the core is sized by the maxima below; nothing is allocated.
 * Each maximum may be overridden on the compiler command line (-DCTL_MAX_ORDER=6 ...).
 * Memory per controller grows as CTL_MAX_NEURONS * CTL_MAX_ORDER floats per network.
 */
#ifndef CTL_CONFIG_H
#define CTL_CONFIG_H

#if !defined(__STDC_VERSION__) || (__STDC_VERSION__ < 199901L)
#error "The control core needs a C99 compiler (-std=c99 or later)."
#endif

/** Largest plant order n supported (phase-variable form, x in R^n). At least 4. */
#ifndef CTL_MAX_ORDER
#define CTL_MAX_ORDER 4
#endif

/** Largest number of hidden Gaussian neurons H of each RBF network (f and g). */
#ifndef CTL_MAX_NEURONS
#define CTL_MAX_NEURONS 16
#endif

/** Parameters of one network: H Gaussian weights plus the bias weight b, eq. (5). */
#define CTL_MAX_THETA (CTL_MAX_NEURONS + 1)

/** C99 static assertion: a negative array size stops the compile. */
#define CTL_STATIC_ASSERT(cond, name) typedef char ctl_static_assert_##name[(cond) ? 1 : -1]

CTL_STATIC_ASSERT(CTL_MAX_ORDER >= 4, max_order_at_least_4);
CTL_STATIC_ASSERT(CTL_MAX_ORDER <= 16, max_order_at_most_16);
CTL_STATIC_ASSERT(CTL_MAX_NEURONS >= 1, max_neurons_positive);
CTL_STATIC_ASSERT(CTL_MAX_NEURONS <= 255, max_neurons_fits_uint8);

/** Overridable assertion for programming errors (never for bad data, which is returned). */
#ifndef CTL_ASSERT
#define CTL_ASSERT(x) ((void)0)
#endif

#endif /* CTL_CONFIG_H */
