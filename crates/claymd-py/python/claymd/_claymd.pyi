"""Type stubs of the native module (crates/claymd-py/src/lib.rs)."""

from os import PathLike
from typing import Callable, Optional, Sequence, TypedDict, Union

__version__: str

Value = Union[bool, int, float, str, Sequence["Value"]]

class Problem(TypedDict):
    key: str
    value: str
    allowed: str

class Summary(TypedDict):
    reason: str
    step: int
    steps_done: int
    wall_s: float
    message: Optional[str]

class ClaymdError(Exception): ...

class ConfigError(ClaymdError):
    problems: list[Problem]

class BlowUp(ClaymdError): ...

class Config:
    @staticmethod
    def load(path: Union[str, PathLike[str]]) -> Config: ...
    @staticmethod
    def default() -> Config: ...
    @staticmethod
    def from_toml(text: str, base_dir: Union[str, PathLike[str]] = ".") -> Config: ...
    def set(self, key: str, value: Value) -> None: ...
    def validate(self) -> list[Problem]: ...
    def to_toml(self) -> str: ...

def run(
    config: Config,
    output: Union[str, PathLike[str]],
    threads: Optional[int] = None,
    progress: Optional[Callable[[int, int], None]] = None,
    force: bool = False,
) -> Summary: ...
def resume(
    output: Union[str, PathLike[str]],
    steps: Optional[int] = None,
    threads: Optional[int] = None,
    progress: Optional[Callable[[int, int], None]] = None,
) -> Summary: ...
def run_complete(output: Union[str, PathLike[str]]) -> bool: ...
