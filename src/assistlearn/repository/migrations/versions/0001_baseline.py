"""Baseline: the schema as it was when migrations began (layout version 1, with ``policies``).

Revision 0001, the first. A repository made before migrations has no
``alembic_version`` table; it is at this revision (``repo upgrade`` stamps it so).
Frozen: a later change to :mod:`assistlearn.repository.models` gets a revision of
its own, never an edit here.
"""

import sqlalchemy as sa
from alembic import op

revision = "0001"
down_revision = None
branch_labels = None
depends_on = None


def upgrade() -> None:
    # Idempotent: a repository from before revisions has no alembic_version, so Alembic runs
    # this on it, and it may lack a table added to layout 1 without a revision (policies).
    have = set(sa.inspect(op.get_bind()).get_table_names())
    if 'assistlearn_meta' not in have:
        op.create_table('assistlearn_meta',
            sa.Column('key', sa.String(length=64), nullable=False),
            sa.Column('value', sa.Text(), nullable=False),
            sa.PrimaryKeyConstraint('key')
        )
        # What opening a new repository writes: an assistlearn repository of layout version 1.
        meta = sa.table("assistlearn_meta", sa.column("key", sa.String), sa.column("value", sa.Text))
        op.bulk_insert(meta, [{"key": "application", "value": "assistlearn"}, {"key": "schema_version", "value": "1"}])
    if 'imports' not in have:
        op.create_table('imports',
            sa.Column('id', sa.Integer(), nullable=False),
            sa.Column('source', sa.Text(), nullable=True),
            sa.Column('created', sa.DateTime(timezone=True), nullable=False),
            sa.Column('count', sa.Integer(), nullable=False),
            sa.PrimaryKeyConstraint('id')
        )
    if 'models' not in have:
        op.create_table('models',
            sa.Column('id', sa.Integer(), nullable=False),
            sa.Column('name', sa.String(length=255), nullable=False),
            sa.Column('kind', sa.String(length=64), nullable=False),
            sa.Column('created', sa.DateTime(timezone=True), nullable=False),
            sa.Column('uri', sa.Text(), nullable=False),
            sa.Column('params', sa.JSON(), nullable=False),
            sa.Column('metrics', sa.JSON(), nullable=False),
            sa.PrimaryKeyConstraint('id')
        )
        op.create_index(op.f('ix_models_kind'), 'models', ['kind'], unique=False)
    if 'policies' not in have:
        op.create_table('policies',
            sa.Column('user', sa.String(length=255), nullable=False),
            sa.Column('activity', sa.String(length=255), nullable=False),
            sa.Column('npz', sa.LargeBinary(), nullable=False),
            sa.Column('turns', sa.Integer(), nullable=False),
            sa.Column('sessions', sa.Integer(), nullable=False),
            sa.Column('updated', sa.DateTime(timezone=True), nullable=False),
            sa.CheckConstraint('sessions >= 0', name='ck_policy_sessions'),
            sa.CheckConstraint('turns >= 0', name='ck_policy_turns'),
            sa.PrimaryKeyConstraint('user', 'activity')
        )
    if 'settings' not in have:
        op.create_table('settings',
            sa.Column('key', sa.String(length=255), nullable=False),
            sa.Column('value', sa.JSON(), nullable=False),
            sa.PrimaryKeyConstraint('key')
        )
    if 'demonstrations' not in have:
        op.create_table('demonstrations',
            sa.Column('pk', sa.Integer(), nullable=False),
            sa.Column('id', sa.String(length=255), nullable=False),
            sa.Column('import_id', sa.Integer(), nullable=False),
            sa.Column('demonstrator', sa.String(length=255), nullable=False),
            sa.Column('activity', sa.String(length=255), nullable=False),
            sa.Column('number', sa.Integer(), nullable=False),
            sa.Column('behavior', sa.String(length=255), nullable=False),
            sa.Column('step', sa.String(length=255), nullable=False),
            sa.Column('functioning', sa.String(length=32), nullable=False),
            sa.Column('activity_state', sa.String(length=32), nullable=False),
            sa.Column('rate_hz', sa.Double(), nullable=False),
            sa.Column('n_frames', sa.Integer(), nullable=False),
            sa.Column('usable', sa.Boolean(), nullable=False),
            sa.Column('unusable_reason', sa.Text(), nullable=True),
            sa.Column('speech_label', sa.String(length=32), nullable=True),
            sa.Column('movement_label', sa.String(length=32), nullable=True),
            sa.CheckConstraint("activity_state IN ('completed', 'idle', 'repeating', 'incorrect', 'declining')", name='ck_activity_state'),
            sa.CheckConstraint("functioning IN ('focused', 'distracted', 'memory_lapse', 'misjudgment', 'apathetic')", name='ck_functioning'),
            sa.CheckConstraint("movement_label IS NULL OR movement_label IN ('high', 'medium', 'low')", name='ck_movement_label'),
            sa.CheckConstraint("speech_label IS NULL OR speech_label IN ('assertive', 'suggestive', 'other')", name='ck_speech_label'),
            sa.CheckConstraint('n_frames > 0', name='ck_n_frames'),
            sa.ForeignKeyConstraint(['import_id'], ['imports.id'], ),
            sa.PrimaryKeyConstraint('pk'),
            sa.UniqueConstraint('id')
        )
        op.create_index(op.f('ix_demonstrations_activity'), 'demonstrations', ['activity'], unique=False)
        op.create_index('ix_demonstrations_behavior_labels', 'demonstrations', ['behavior', 'speech_label', 'movement_label'], unique=False)
        op.create_index(op.f('ix_demonstrations_demonstrator'), 'demonstrations', ['demonstrator'], unique=False)
        op.create_index(op.f('ix_demonstrations_import_id'), 'demonstrations', ['import_id'], unique=False)
        op.create_index('ix_demonstrations_scenario', 'demonstrations', ['step', 'functioning', 'activity_state'], unique=False)
    if 'model_imports' not in have:
        op.create_table('model_imports',
            sa.Column('model_id', sa.Integer(), nullable=False),
            sa.Column('import_id', sa.Integer(), nullable=False),
            sa.ForeignKeyConstraint(['import_id'], ['imports.id'], ),
            sa.ForeignKeyConstraint(['model_id'], ['models.id'], ),
            sa.PrimaryKeyConstraint('model_id', 'import_id')
        )
    if 'joint_frames' not in have:
        op.create_table('joint_frames',
            sa.Column('demonstration_pk', sa.Integer(), nullable=False),
            sa.Column('frame', sa.Integer(), nullable=False),
            sa.Column('left_shoulder', sa.Double(), nullable=False),
            sa.Column('left_elbow_pitch', sa.Double(), nullable=False),
            sa.Column('left_elbow_yaw', sa.Double(), nullable=False),
            sa.Column('right_shoulder', sa.Double(), nullable=False),
            sa.Column('right_elbow_pitch', sa.Double(), nullable=False),
            sa.Column('right_elbow_yaw', sa.Double(), nullable=False),
            sa.ForeignKeyConstraint(['demonstration_pk'], ['demonstrations.pk'], ),
            sa.PrimaryKeyConstraint('demonstration_pk', 'frame')
        )
    if 'utterances' not in have:
        op.create_table('utterances',
            sa.Column('demonstration_pk', sa.Integer(), nullable=False),
            sa.Column('position', sa.Integer(), nullable=False),
            sa.Column('start_s', sa.Double(), nullable=False),
            sa.Column('end_s', sa.Double(), nullable=False),
            sa.Column('text', sa.Text(), nullable=False),
            sa.Column('audio', sa.Text(), nullable=True),
            sa.ForeignKeyConstraint(['demonstration_pk'], ['demonstrations.pk'], ),
            sa.PrimaryKeyConstraint('demonstration_pk', 'position')
        )


def downgrade() -> None:
    op.drop_table('utterances')
    op.drop_table('joint_frames')
    op.drop_table('model_imports')
    op.drop_table('demonstrations')
    op.drop_table('settings')
    op.drop_table('policies')
    op.drop_table('models')
    op.drop_table('imports')
    op.drop_table('assistlearn_meta')
