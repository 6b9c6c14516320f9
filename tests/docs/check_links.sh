#!/bin/sh
# The documentation points only at what a clone has:
#
#	check_links.sh ROOT [FILE...]
#
# FILEs (relative to ROOT; default README.md and docs/*.md) are read as
# Markdown. Every relative link target, [text](path) or [label]: path, must
# exist and resolve inside ROOT (a #fragment is ignored; URLs with a scheme
# and bare #anchors are not checked). Inline code that names a file of the
# tree by its path (`dir/name.md`, .c, .h, .sh, .cmake, .txt; outside fenced
# blocks) must exist relative to ROOT. Nothing may name the notes outside the
# project (../shared, /work/), in links, code or text. One line per problem,
# "FILE:LINE: TARGET: why", then exit 1; exit 0 when there is none.
set -u
root=$(realpath -e "$1") || exit 2
shift
cd "$root" || exit 2
[ $# -gt 0 ] || set -- README.md docs/*.md
problems=0
checked=0

problem() {
	echo "$1:$2: $3: $4"
	problems=$((problems + 1))
}

# Items of one file, one per line: LINE<TAB>KIND<TAB>TARGET, KIND one of
# link (a link target), code (a path in inline code), outside (a line naming
# the notes outside the project).
items() {
	awk '
	/^[ \t]*(```|~~~)/ { fenced = !fenced; next }
	{
		if ($0 ~ /\.\.\/shared|\/work\//)
			printf "%d\toutside\t%s\n", NR, $0
		if (fenced)
			next
		s = $0
		while (match(s, /\]\([^) \t]+([ \t]+"[^"]*")?\)/)) {
			t = substr(s, RSTART + 2, RLENGTH - 3)
			sub(/[ \t].*/, "", t)
			printf "%d\tlink\t%s\n", NR, t
			s = substr(s, RSTART + RLENGTH)
		}
		if (match($0, /^ ? ? ?\[[^]]+\]:[ \t]*[^ \t]+/)) {
			t = substr($0, RSTART, RLENGTH)
			sub(/^[^]]*\]:[ \t]*/, "", t)
			printf "%d\tlink\t%s\n", NR, t
		}
		s = $0
		while (match(s, /`[^`]+`/)) {
			t = substr(s, RSTART + 1, RLENGTH - 2)
			if (t !~ /^\.\.\// && t ~ /^[A-Za-z0-9_.][A-Za-z0-9_.\/-]*\/[A-Za-z0-9_.-]+\.(md|c|h|sh|cmake|txt)$/)
				printf "%d\tcode\t%s\n", NR, t
			s = substr(s, RSTART + RLENGTH)
		}
	}' "$1"
}

tab=$(printf '\t')
for f in "$@"; do
	if [ ! -f "$f" ]; then
		problem "$f" 0 "$f" "no such file to check"
		continue
	fi
	dir=$(dirname "$f")
	items "$f" >"${TMPDIR:-/tmp}/check_links.$$"
	while IFS="$tab" read -r line kind target; do
		checked=$((checked + 1))
		case $kind in
		outside)
			problem "$f" "$line" "$(echo "$target" | grep -o '\.\./shared[^ )`]*\|/work/[^ )`]*' | head -n 1)" \
				"names notes outside the project"
			continue
			;;
		code)
			[ -e "$target" ] || problem "$f" "$line" "$target" "no such file in the tree"
			continue
			;;
		esac
		target=${target#<}
		target=${target%>}
		case $target in
		'#'* | [a-zA-Z]*:*) continue ;;
		esac
		path=${target%%#*}
		case $path in
		/*) problem "$f" "$line" "$target" "an absolute path, not a file of the clone"; continue ;;
		esac
		real=$(realpath -e "$dir/$path" 2>/dev/null)
		if [ -z "$real" ]; then
			problem "$f" "$line" "$target" "no such file"
			continue
		fi
		case $real in
		"$root" | "$root"/*) ;;
		*) problem "$f" "$line" "$target" "outside the clone" ;;
		esac
	done <"${TMPDIR:-/tmp}/check_links.$$"
	rm -f "${TMPDIR:-/tmp}/check_links.$$"
done
if [ "$problems" -gt 0 ]; then
	echo "$problems problem(s) in $# file(s)"
	exit 1
fi
echo "$checked link(s) and path(s) in $# file(s), all inside the clone"
