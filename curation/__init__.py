"""maction-curation: the library behind the ``maction`` command and the annotation app."""

__version__ = "0.1.0"
