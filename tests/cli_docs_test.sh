#!/usr/bin/env bash
# docs/cli.md against the generated --help: each command's section lists exactly the options its --help
# lists (long names), so neither can gain or lose an option without the other.
brume=$1
docs=$2
fails=0
for cmd in render info bench convert slice merge "farm submit" "farm status" "farm resubmit"; do
    help_opts=$("$brume" $cmd --help | grep -oE '^  (-[a-zA-Z],)?--[a-z0-9-]+' | grep -oE -- '--[a-z0-9-]+' | sort -u)
    doc_opts=$(awk -v h="## brume $cmd" '$0 == h {on = 1; next} /^## / {on = 0} on' "$docs" |
               grep -E '^\| `' | cut -d'|' -f2 | grep -oE -- '--[a-z0-9-]+' | sort -u)
    missing=$(comm -23 <(echo "$help_opts") <(echo "$doc_opts"))
    extra=$(comm -13 <(echo "$help_opts") <(echo "$doc_opts"))
    [ -z "$help_opts" ] && { echo "FAIL $cmd: --help lists no options"; fails=$((fails + 1)); }
    [ -n "$missing" ] && { echo "FAIL $cmd: in --help, not in docs/cli.md:" $missing; fails=$((fails + 1)); }
    [ -n "$extra" ] && { echo "FAIL $cmd: in docs/cli.md, not in --help:" $extra; fails=$((fails + 1)); }
    echo "$cmd: $(echo "$help_opts" | wc -l) options"
done
[ "$fails" = 0 ] || exit 1
