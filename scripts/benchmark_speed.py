"""Speed benchmark of issue 6 (same code as ``vision-avoid bench``, :mod:`baselines.bench_cmd`).

python scripts/benchmark_speed.py [--quick] [--repeats 3] [--sections 1 2 3 4 5] [--out bench.json]
"""

from baselines.bench_cmd import main

if __name__ == "__main__":
    main()
