import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
# test this checkout's sources even when another checkout is installed
sys.path.insert(0, str(HERE.parent / "src"))
