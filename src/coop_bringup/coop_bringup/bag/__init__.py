"""Recording and replay of ROS 2 topics in rosbag2's bag layout (Jazzy): ``metadata.yaml`` plus one
chunked MCAP file, readable by rosbag2, ``rosbags`` and ``mcap_ros2`` (``ros2 bag`` itself is not
installable here).

* :class:`BagWriter` writes a bag (the recorder's storage; usable directly from Python).
* :class:`BagReader` reads one: raw records, deserialized messages, numpy columns of fields.
* :func:`recover` rebuilds a bag whose recorder was killed.
* ``bag_recorder`` (:mod:`.recorder`) is the recording node; ``coop-bag`` (:mod:`.cli`) has
  ``info``, ``play`` and ``recover``.
"""

from .metadata import BagMetadata, TopicMetadata, read_metadata
from .qos import QosProfile
from .reader import BagReader, RawMessage
from .recover import RecoverReport, recover
from .schema import MessageDefinition, message_definition, type_description_hash
from .writer import BagWriter

__all__ = [
    "BagMetadata", "BagReader", "BagWriter", "MessageDefinition", "QosProfile", "RawMessage",
    "RecoverReport", "TopicMetadata", "message_definition", "read_metadata", "recover",
    "type_description_hash",
]
