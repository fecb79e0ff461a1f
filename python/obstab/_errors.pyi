from typing import Optional

class InputError(ValueError):
    source: Optional[str]
    key: Optional[str]
    value: Optional[str]
    rule: Optional[str]
    def __init__(self, message: str, key: Optional[str] = None, value: Optional[str] = None,
                 rule: Optional[str] = None) -> None: ...

class ComputationError(RuntimeError): ...
