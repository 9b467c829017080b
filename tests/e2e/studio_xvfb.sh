#!/usr/bin/env bash
# Drives `scenelabel studio` in a real window under Xvfb with real X input (xdotool): the box
# tool, one click at the window centre (where --look-at puts the object), Ctrl+S, Ctrl+Q. With
# `keys:K1,K2,...` instead of `shift`, those xdotool keys instead of the tool and the click.
# Usage: studio_xvfb.sh <scenelabel binary> <scene> <x,y,z to look at> <distance> [shift|keys:...]
set -euo pipefail
BIN=$1 SCENE=$2 LOOK=$3 DIST=$4 MODE=${5:-}
export BIN SCENE LOOK DIST MODE
xvfb-run -a -s "-screen 0 1280x800x24" bash -c '
  set -euo pipefail
  "$BIN" studio "$SCENE" --look-at "$LOOK" --distance "$DIST" &
  PID=$!
  WID=$(timeout 60 xdotool search --sync --name "scenelabel studio")
  WID=${WID%%$'"'"'\n'"'"'*}
  sleep 2
  # keys: mode leaves the X focus as Xvfb has it (no window manager: the window under the
  # pointer gets the keys), where the Tab handling of ImGui once took over the panel.
  if [ "${MODE#keys:}" = "$MODE" ]; then xdotool windowfocus --sync "$WID" || true; fi
  if [ "${MODE#keys:}" != "$MODE" ]; then
    for k in $(echo "${MODE#keys:}" | tr , " "); do xdotool key --clearmodifiers "$k"; sleep 0.3; done
  else
    xdotool key b
    xdotool mousemove --sync 640 400
    sleep 0.5
    if [ "$MODE" = shift ]; then xdotool keydown shift click 1 keyup shift; else xdotool click 1; fi
  fi
  sleep 1
  xdotool key ctrl+s
  sleep 1
  xdotool key ctrl+q
  for i in $(seq 50); do kill -0 $PID 2>/dev/null || break; sleep 0.2; done
  if kill -0 $PID 2>/dev/null; then echo "studio did not quit" >&2; kill $PID; exit 1; fi
  wait $PID
'
