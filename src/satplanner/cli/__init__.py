"""The ``satplanner`` command line: a thin layer over the library."""
