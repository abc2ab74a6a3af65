# Sourced by the scripts that start lbr_sim in the background, then a controller on its bus.
# lbr_sim prints its banner once its socket is bound and its nodes are powered: the controller's
# NMT reset must not go out before (on a slow host a fixed sleep was not always enough).
wait_for_sim() {  # wait_for_sim STDERR_FILE PID
  for _ in $(seq 1 200); do
    grep -q "^lbr_sim: .* on " "$1" 2>/dev/null && return 0
    kill -0 "$2" 2>/dev/null || { echo "lbr_sim ended at start:"; cat "$1"; return 1; }
    sleep 0.05
  done
  echo "lbr_sim did not start within 10 s"; return 1
}
