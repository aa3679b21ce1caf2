#!/usr/bin/env bash
# Every variant of the GPU raycaster that src/gpu/raycaster.cpp can build (its defines) compiles with
# glslangValidator, as GLSL 4.30 for OpenGL. Without glslang-tools it skips (exit 77); under CI=true it fails.
set -u
shader=$1 include=$2
if ! command -v glslangValidator >/dev/null; then
    echo "glslangValidator is not installed (apt-get install glslang-tools)"
    [ "${CI:-}" = true ] && exit 1
    exit 77
fi
fails=0 n=0
for entry in "" "-DSHADOW_BUILD" "-DPROBE"; do
  for filter in "" "-DTRILINEAR" "-DTRILINEAR -DHARDWARE_FETCH"; do
    for kernel in "" "-DMARCH" "-DMARCH -DTRANSFER" "-DMARCH -DLIGHTS" "-DPROJECTION" "-DPROJECTION -DTRANSFER"; do
      for emission in "" "-DEMISSION"; do
        # the other entries take only the filter's defines (src/gpu/raycaster.cpp, shaderSource)
        [ -n "$entry" ] && { [ -n "$kernel" ] || [ -n "$emission" ]; } && continue
        defines="$entry $filter $kernel $emission"
        n=$((n + 1))
        if ! out=$(glslangValidator -l -I"$include" $defines "$shader" 2>&1); then
            echo "FAIL: $defines"
            echo "$out" | head -5
            fails=$((fails + 1))
        fi
      done
    done
  done
done
echo "$n variants compiled, $fails failed"
[ "$fails" = 0 ]
