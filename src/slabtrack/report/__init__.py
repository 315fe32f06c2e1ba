"""The reproduction report of Aggestam et al. (2022): every table and figure of §5 beside the paper's
values (``slabtrack.paper``), one section module per part of the paper, rendered as self-contained HTML and
Markdown with run metadata."""

from slabtrack.report.build import SECTION_MODULES, Reproduction, reproduce

__all__ = ["SECTION_MODULES", "Reproduction", "reproduce"]
