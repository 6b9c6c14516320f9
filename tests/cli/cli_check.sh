#!/bin/sh
# The command-line convention, checked for one program (README, "Command lines"):
#
#	cli_check.sh PROGRAM CASES
#
# PROGRAM --help: exit 0, first line "NAME: what it is", a Usage and an
# Example section, nothing on stderr. PROGRAM --version: exit 0, one line
# "NAME VERSION". Then each line of CASES (blank lines and # comments skipped):
#
#	help SUBCOMMAND            SUBCOMMAND --help behaves as --help does
#	ok ARGS...                 exits 0
#	EXPECT | ARGS...           a usage error: exit 2, exactly one line on
#	                           stderr, "NAME: " first, containing EXPECT
#	                           (the flag), and no file created
#
# ARGS are split at blanks (no quoting); the word '' stands for an empty
# argument. Each case runs in an empty scratch directory, bounded by timeout.
# $AALR_EMU (set by ctest in a cross tree: qemu-user) goes before PROGRAM.
set -u
prog=$1
cases=$2
name=$(basename "$prog")
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT INT TERM
fails=0
n=0

fail() {
	echo "FAIL: $name $*"
	fails=$((fails + 1))
}

# run ARGS...: rc, $scratch/out, $scratch/err; the case directory is $scratch/case.
run() {
	rm -rf "$scratch/case"
	mkdir "$scratch/case"
	(cd "$scratch/case" && exec timeout -k 5 30 ${AALR_EMU:-} "$prog" "$@") \
		>"$scratch/out" 2>"$scratch/err" </dev/null
	rc=$?
	n=$((n + 1))
}

check_help() {
	label=$1
	shift
	run "$@"
	first=$(head -n 1 "$scratch/out")
	[ "$rc" -eq 0 ] || fail "$label: exit $rc, want 0 ($(head -n 1 "$scratch/err"))"
	case "$first" in
	"$name: "?* | "$name "*": "?*) ;;
	*) fail "$label: first line '$first', want '$name: <what it is>'" ;;
	esac
	grep -q '^Usage: ' "$scratch/out" || fail "$label: no 'Usage:' line"
	grep -q '^Example' "$scratch/out" || fail "$label: no 'Example' section"
	[ -s "$scratch/err" ] && fail "$label: wrote to stderr: $(head -n 1 "$scratch/err")"
}

check_help "--help" --help
run --version
[ "$rc" -eq 0 ] || fail "--version: exit $rc, want 0"
[ "$(wc -l <"$scratch/out")" -eq 1 ] || fail "--version: want one line"
grep -q "^$name [0-9]" "$scratch/out" || fail "--version: '$(cat "$scratch/out")', want '$name VERSION'"

while IFS= read -r line || [ -n "$line" ]; do
	case "$line" in
	'' | '#'*) continue ;;
	esac
	case "$line" in
	'help '*)
		sub=${line#help }
		# shellcheck disable=SC2086
		check_help "$sub --help" $sub --help
		continue
		;;
	'ok '*)
		args=${line#ok }
		# shellcheck disable=SC2086
		set -- $args
		run "$@"
		[ "$rc" -eq 0 ] || fail "'$args': exit $rc, want 0 ($(head -n 1 "$scratch/err"))"
		continue
		;;
	*'|'*) ;;
	*)
		echo "cli_check.sh: $cases: bad line: $line" >&2
		exit 2
		;;
	esac
	expect=${line%%|*}
	expect=$(echo "$expect" | sed 's/^ *//; s/ *$//')
	args=${line#*|}
	set -f
	# shellcheck disable=SC2086
	set -- $args
	set +f
	# '' is an empty argument.
	for a in "$@"; do
		shift
		if [ "$a" = "''" ]; then set -- "$@" ""; else set -- "$@" "$a"; fi
	done
	run "$@"
	lines=$(wc -l <"$scratch/err")
	msg=$(head -n 1 "$scratch/err")
	[ "$rc" -eq 2 ] || fail "'$args': exit $rc, want 2 (stderr: $msg)"
	[ "$lines" -eq 1 ] || fail "'$args': $lines lines on stderr, want 1"
	case "$msg" in
	"$name: "*"$expect"*) ;;
	*) fail "'$args': stderr '$msg', want '$name: ...$expect...'" ;;
	esac
	[ -z "$(ls -A "$scratch/case")" ] || fail "'$args': created $(ls -A "$scratch/case")"
done <"$cases"

if [ "$fails" -ne 0 ]; then
	echo "$name: $fails of $n checks failed"
	exit 1
fi
echo "$name: $n command lines as the convention says"
