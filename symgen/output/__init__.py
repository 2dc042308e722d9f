"""The write protocol of `symgen generate`: replace only what symgen wrote, one file at a time.

The output folder is used in place (never renamed, deleted or recreated), so its mode, owner,
a mount point or bind mount, and a symbolic link to it all stay as they are. It must be
absent (created), empty, or hold symgen output, recognised by its metadata file
``<robot>.json`` (JSON with ``"generator": "symgen …"`` and ``"robot": "<robot>"``). Only that
file and those it lists (its ``"files"``; in older outputs without it, ``<robot>.h .c .py`` as
its options' languages say) are symgen's; every other file is the user's, never touched.
Anything else is refused (`OutputFolderError`, exit 2) before anything is written.

Commit protocol, inside the folder, under an exclusive ``flock`` on the folder itself:
  1. roll forward an earlier run's journal, then remove dead runs' staging files;
  2. stage every new file as ``.symgen-<token>-<name>`` (written, fsynced);
  3. stage the journal (the renames and removals planned) and fsync the folder;
  4. rename the journal to ``.symgen-journal``: the commit point;
  5. unlink old files the new output lacks, then ``os.replace`` each staged file onto its
     name, the metadata last;
  6. unlink the journal.
An interruption before 4 leaves the old output (plus staging litter that step 1 of the next
run removes); after 4 the next run (or `settle`, or a reader through `settled`) completes the
renames. SIGINT during 4–6 is deferred until 6 is done. `commit._fault` is called between steps so
tests can interrupt every step deterministically.

A journal is as untrusted as any file in a folder (a checkout can carry one), so rolling one
forward does no more than a run for its robot could: it is applied only when it is this user's,
in a folder that holds symgen output (or only what the journal itself renamed), and then only
the renames of staging files that exist, onto absent names or files the robot's metadata lists,
and only the removals of files that metadata lists with the journal's SHA-256 (`_journal_problem`,
`_removable`); otherwise `JournalRefusedError`, nothing applied.  Staging litter is removed only in
a folder that holds symgen output.

One module per part of it: `folder.py` (the folder's descriptor, its lock, fsync, SIGINT deferred),
`ownership.py` (which files are symgen's; the plan of a replacement, or the refusal), `journal.py`
(recovery: a journal read, checked and rolled forward; `settle`, `settled`) and `commit.py` (the
staging and the commit: `replace_output`, and `check_output` that refuses early).

A utility (codegen and simulation both write through it).

May import: its own package; nothing else of symgen.
"""

from __future__ import annotations

from .commit import OutputInterrupted, WriteResult, check_output, replace_output
from .folder import OutputFolderError
from .journal import JournalRefusedError, settle, settled
from .ownership import IGNORED_WHEN_EMPTY, JOURNAL, STAGING, outputs_in

__all__ = ["IGNORED_WHEN_EMPTY", "JOURNAL", "STAGING", "JournalRefusedError", "OutputFolderError",
           "OutputInterrupted", "WriteResult", "check_output", "outputs_in", "replace_output", "settle", "settled"]
