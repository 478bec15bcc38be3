"""``python -m space_docking.bench --worker NAME CONFIG_JSON``: one helper process."""
import sys

from space_docking.bench.workers import worker_main

if __name__ == "__main__":
    sys.exit(worker_main(sys.argv[1:]))
