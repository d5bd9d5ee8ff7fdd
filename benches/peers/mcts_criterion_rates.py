# Prints the throughput medians of criterion output read on stdin, one line per benchmark:
# "<label> <benchmark> median/s <median> [<low> <high>]" (used by mcts_measure.sh).
import sys, re
# Parse criterion stdout: benchmark name lines followed by "thrpt:  [lo mid hi]" (first thrpt line only).
name = None
for line in sys.stdin:
    line = line.rstrip()
    m = re.match(r'^(mcts_\S+)', line)
    if m:
        name = m.group(1)
        rest = line[len(name):]
        if 'thrpt' not in rest:
            continue
        line = rest
    if name and 'thrpt:' in line:
        nums = re.findall(r'([0-9.]+) (Melem|Kelem|elem)/s', line)
        if nums:
            scale = {'Melem': 1e6, 'Kelem': 1e3, 'elem': 1}
            vals = [float(v) * scale[u] for v, u in nums]
            print(f"{sys.argv[1]} {name} median/s {vals[1]:.0f} [{vals[0]:.0f} {vals[2]:.0f}]")
            name = None
