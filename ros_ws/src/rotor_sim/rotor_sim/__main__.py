"""Entry point of ``python -m rotor_sim``."""

from .cli import console_main

if __name__ == "__main__":
    console_main()
