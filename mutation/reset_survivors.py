"""Forget the results of a session's surviving mutants, so that ``cosmic-ray exec`` tests only
them again (after tests were added: a killed mutant stays killed when tests are only added).

Usage: python mutation/reset_survivors.py SESSION.sqlite
"""

from __future__ import annotations

import sqlite3
import sys


def main(session: str) -> int:
    db = sqlite3.connect(session)
    count = db.execute("delete from work_results where test_outcome = 'SURVIVED'").rowcount
    db.commit()
    print(f"{session}: {count} surviving mutants to test again")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
