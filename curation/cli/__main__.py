"""``python -m curation.cli`` runs the ``maction`` command."""

from curation.cli import main

main()
