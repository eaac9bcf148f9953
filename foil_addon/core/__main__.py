"""``python -m foil_addon.core IN -o OUT``: see cli.py; ``... batch IN_DIR -o OUT_DIR``: batch/cli.py."""

import sys

if __name__ == "__main__":
    if sys.argv[1:2] == ["batch"]:
        from .batch.cli import main as batch_main
        raise SystemExit(batch_main(sys.argv[2:]))
    from .cli import main
    raise SystemExit(main())
