/* SPDX-License-Identifier: MIT */
/* The handlers' param checks: each refusal names its param. */
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "sup_socket.h"

int sup_rpc_fail(struct sup_rpc_error *err, int code, const char *fmt, ...)
{
	va_list ap;

	err->code = code;
	va_start(ap, fmt);
	vsnprintf(err->message, sizeof(err->message), fmt, ap);
	va_end(ap);
	return -EINVAL;
}

/* The member @name of an object @params: 1 with *v, 0 absent and optional,
 * -EINVAL otherwise. */
static int member(const json_t *params, const char *name, bool required, const json_t **v,
		  struct sup_rpc_error *err)
{
	if (params && !json_is_object(params))
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: expected an object");
	*v = params ? json_object_get(params, name) : NULL;
	if (*v)
		return 1;
	if (required)
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS, "invalid params: %s: missing",
				    name);
	return 0;
}

int sup_rpc_param_double(const json_t *params, const char *name, bool required, double lo,
			 double hi, double *out, struct sup_rpc_error *err)
{
	const json_t *v = NULL;
	int rc = member(params, name, required, &v, err);
	double x;

	if (rc <= 0)
		return rc;
	if (!json_is_number(v))
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: %s: expected a number", name);
	x = json_number_value(v);
	if (!(x >= lo && x <= hi))
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: %s: %g not in [%g, %g]", name, x, lo, hi);
	*out = x;
	return 1;
}

int sup_rpc_param_int(const json_t *params, const char *name, bool required, long long lo,
		      long long hi, long long *out, struct sup_rpc_error *err)
{
	const json_t *v = NULL;
	int rc = member(params, name, required, &v, err);
	long long x;

	if (rc <= 0)
		return rc;
	if (!json_is_integer(v))
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: %s: expected an integer", name);
	x = json_integer_value(v);
	if (!(x >= lo && x <= hi))
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: %s: %lld not in [%lld, %lld]", name, x, lo, hi);
	*out = x;
	return 1;
}

int sup_rpc_param_string(const json_t *params, const char *name, bool required,
			 size_t max_len, const char **out, struct sup_rpc_error *err)
{
	const json_t *v = NULL;
	int rc = member(params, name, required, &v, err);
	size_t n;

	if (rc <= 0)
		return rc;
	if (!json_is_string(v))
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: %s: expected a string", name);
	n = json_string_length(v);
	/* JSON's \u0000 would cut the C string short of what was sent. */
	if (n > max_len || strlen(json_string_value(v)) != n)
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: %s: longer than %zu bytes or holds a NUL",
				    name, max_len);
	*out = json_string_value(v);
	return 1;
}

int sup_rpc_param_bool(const json_t *params, const char *name, bool required, bool *out,
		       struct sup_rpc_error *err)
{
	const json_t *v = NULL;
	int rc = member(params, name, required, &v, err);

	if (rc <= 0)
		return rc;
	if (!json_is_boolean(v))
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: %s: expected true or false", name);
	*out = json_is_true(v);
	return 1;
}

int sup_rpc_params_only(const json_t *params, const char *const *names,
			struct sup_rpc_error *err)
{
	const char *key;
	json_t *v;

	if (!params)
		return 0;
	if (!json_is_object(params))
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: expected an object");
	json_object_foreach((json_t *)params, key, v) {
		size_t i = 0;

		while (names[i] && strcmp(names[i], key) != 0)
			i++;
		if (!names[i])
			return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
					    "invalid params: %s: unknown param", key);
	}
	return 0;
}
