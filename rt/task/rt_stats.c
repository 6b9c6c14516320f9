/* SPDX-License-Identifier: MIT */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "rt_internal.h"

void aalr_rt__range_init(struct rt_range *r)
{
	atomic_store_explicit(&r->min_ns, INT64_MAX, memory_order_relaxed);
	atomic_store_explicit(&r->max_ns, INT64_MIN, memory_order_relaxed);
	atomic_store_explicit(&r->sum_ns, 0, memory_order_relaxed);
}

void aalr_rt__range_record(struct rt_range *r, int64_t ns)
{
	/* One writer: plain loads and stores of atomic words, no locked RMW. */
	if (ns < atomic_load_explicit(&r->min_ns, memory_order_relaxed))
		atomic_store_explicit(&r->min_ns, ns, memory_order_relaxed);
	if (ns > atomic_load_explicit(&r->max_ns, memory_order_relaxed))
		atomic_store_explicit(&r->max_ns, ns, memory_order_relaxed);
	atomic_store_explicit(&r->sum_ns,
			      atomic_load_explicit(&r->sum_ns, memory_order_relaxed) + ns,
			      memory_order_relaxed);
}

int aalr_rt__hist_init(struct rt_hist *h, uint32_t bins)
{
	memset(h, 0, sizeof(*h));
	if (bins == 0 || bins > 10000000)
		return -EINVAL;
	h->counts = calloc(bins, sizeof(*h->counts));
	if (!h->counts)
		return -ENOMEM;
	h->bins = bins;
	aalr_rt__range_init(&h->range);
	return 0;
}

void aalr_rt__hist_free(struct rt_hist *h)
{
	free(h->counts);
	h->counts = NULL;
}

void aalr_rt__hist_record(struct rt_hist *h, int64_t ns)
{
	/* Truncated whole microseconds, as cyclictest bins them; an early
	 * wake (negative) lands in bin 0 but keeps its exact value in min. */
	int64_t us = ns > 0 ? ns / 1000 : 0;

	if (us < h->bins)
		aalr_rt__add(&h->counts[us], 1);
	else
		aalr_rt__add(&h->overflow, 1);
	aalr_rt__range_record(&h->range, ns);
}

int aalr_rt__hist_snapshot(const struct rt_hist *h, struct aalr_rt_hist_snap *snap)
{
	uint64_t in_bins = 0, beyond = 0;

	if (!snap || !snap->counts || snap->bins == 0)
		return -EINVAL;
	for (uint32_t i = 0; i < h->bins || i < snap->bins; i++) {
		uint64_t c = i < h->bins
			? atomic_load_explicit(&h->counts[i], memory_order_relaxed) : 0;

		if (i < snap->bins) {
			snap->counts[i] = c;
			in_bins += c;
		} else {
			beyond += c;
		}
	}
	/* Taken word by word while the writer may run: the totals are made
	 * from the words copied, so they always agree with the bins. */
	snap->overflow = beyond + atomic_load_explicit(&h->overflow, memory_order_relaxed);
	snap->samples = in_bins + snap->overflow;
	snap->min_ns = atomic_load_explicit(&h->range.min_ns, memory_order_relaxed);
	snap->max_ns = atomic_load_explicit(&h->range.max_ns, memory_order_relaxed);
	snap->sum_ns = atomic_load_explicit(&h->range.sum_ns, memory_order_relaxed);
	if (snap->samples == 0)
		snap->min_ns = snap->max_ns = snap->sum_ns = 0;
	return 0;
}

int64_t aalr_rt_hist_quantile_ns(const struct aalr_rt_hist_snap *snap, double q)
{
	uint64_t need, cum = 0;

	if (!snap || snap->samples == 0)
		return 0;
	if (q <= 0)
		return snap->min_ns;
	if (q > 1)
		q = 1;
	/* The rank of the quantile sample, 1-based: ceil(q * samples). */
	need = (uint64_t)(q * (double)snap->samples);
	if ((double)need < q * (double)snap->samples)
		need++;
	if (need == 0)
		need = 1;
	for (uint32_t i = 0; i < snap->bins; i++) {
		cum += snap->counts[i];
		if (cum >= need) {
			int64_t v = (int64_t)i * 1000;

			return v > snap->max_ns ? snap->max_ns : v;
		}
	}
	return snap->max_ns;
}
