# The material's public face (lazy_loader reads this file; see material/__init__.py).

from .chapter import Chapter, Exercise, MaterialError, load_chapter, load_chapters
from .contract import ChapterContract, ContractError, ImageSetup, load_contract
from .student_file import load_submission
from .which_chapter import ChapterChoice, ChapterChoiceError, choose
