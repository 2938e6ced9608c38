"""Link kinds: how one group's output reaches another group's port."""
